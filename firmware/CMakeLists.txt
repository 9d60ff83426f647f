# lqdg-fw: the rig's flight controller (docs/firmware.md). Linux only: SocketCAN, LCM, RT.
#   runner.cpp   the Firmware class: the flight stack's real-time loop thread on SocketCAN/LCM
#   console.cpp  the log and status lines and the JSON summary (their format is an interface)
#   main.cpp     the flags, the configuration and the gains, the main thread's printing
#   sim_rig_driver.cpp  --sim-rig: the SIL's rig (sil/'s lqdg_sil_host: SimRig) flown by the
#                loop thread over the in-memory bus instead of SocketCAN
find_package(CLI11 REQUIRED)
add_executable(lqdg-fw main.cpp runner.cpp console.cpp sim_rig_driver.cpp)
target_include_directories(lqdg-fw PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lqdg-fw PRIVATE lqdg_flight_setup lqdg::design_instances lqdg::socketcan
                      lqdg::telemetry_lcm lqdg_command_lcm lqdg_rt lqdg_sil_host lqdg_build_info
                      lqdg_cli CLI11::CLI11 lqdg_warnings)
set_target_properties(lqdg-fw PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Installed (cmake --install, and the Debian package: tools/scripts/make-deb.sh, docs/firmware.md "On the
# board"): the program, the rig configuration as <sysconfdir>/lqdg/rig.toml (where
# src/install_paths.cpp looks: /etc/lqdg/rig.toml with the prefix /usr), the systemd units with
# the installed paths filled in. The unit directory is Debian 12's /lib/systemd/system for the
# prefix /usr (systemd's own pkg-config variable there), <prefix>/lib/systemd/system otherwise.
include(GNUInstallDirs)
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(lqdg_unitdir_default /lib/systemd/system)
else()
  set(lqdg_unitdir_default ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
endif()
# -DLQDG_SYSTEMD_UNITDIR=<dir> overrides it (not cached by default: the default follows the
# prefix when that changes).
if(NOT LQDG_SYSTEMD_UNITDIR)
  set(LQDG_SYSTEMD_UNITDIR "${lqdg_unitdir_default}")
endif()
set(LQDG_BINDIR ${CMAKE_INSTALL_FULL_BINDIR})
set(LQDG_SYSCONFDIR ${CMAKE_INSTALL_FULL_SYSCONFDIR})
set(LQDG_DOCDIR ${CMAKE_INSTALL_FULL_DATAROOTDIR}/doc/lqdg-fw)
# The package's private programs: install-command-key.sh, which the postinst runs
# (firmware/package/postinst: command_key) and the unit's comment names. lib/, not
# CMAKE_INSTALL_LIBDIR: that is the multiarch library directory on Debian.
set(LQDG_PKGLIBDIR ${CMAKE_INSTALL_PREFIX}/lib/lqdg)
configure_file(lqdg-fw.service.in ${CMAKE_CURRENT_BINARY_DIR}/lqdg-fw.service @ONLY)
install(TARGETS lqdg-fw RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/config/rig.toml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/lqdg)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lqdg-fw.service lqdg-can@.service
        DESTINATION ${LQDG_SYSTEMD_UNITDIR})
# The docs the unit and the package point to, and the systemd-networkd alternative to
# lqdg-can@.service.
install(FILES ${PROJECT_SOURCE_DIR}/docs/firmware.md ${PROJECT_SOURCE_DIR}/docs/telemetry.md
              ${PROJECT_SOURCE_DIR}/docs/loop.md ${PROJECT_SOURCE_DIR}/README.md
        DESTINATION ${LQDG_DOCDIR})
install(FILES examples/80-lqdg-can0.network DESTINATION ${LQDG_DOCDIR}/examples)
# The command socket's receive-buffer limit (net.core.rmem_max), read by systemd-sysctl at boot
# and by the postinst on a running system (docs/security.md "Floods").
install(FILES package/60-lqdg.conf DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysctl.d)
# The board's operator command key (docs/security.md "Keys"; the script lives with the other
# scripts in tools/scripts/).
install(PROGRAMS ${PROJECT_SOURCE_DIR}/tools/scripts/install-command-key.sh
        DESTINATION ${LQDG_PKGLIBDIR})
