# package/: the Debian package (tools/scripts/make-deb.sh) made from this build tree, unpacked
# into a scratch root and its installed lqdg-fw flown with the installed /etc/lqdg/rig.toml
# (test_deb.sh). Label package; it needs every installed program built (the whole tree, as the
# ci preset builds it). In the aarch64 preset the same test makes the arm64 package and runs it
# under qemu-aarch64 (label package;aarch64; not part of the CI run, which builds no arm64).
# Not in the sanitizer build: nobody packages it, and ASan's instrumentation records the
# sources' absolute paths in the programs (its global-variable descriptors), which the test
# would rightly refuse.
if(TARGET lqdg-fw AND TARGET lqdg-cmd AND TARGET lqdg-rig-sim AND TARGET lqdg-design
   AND TARGET lqdg-candump AND TARGET lqdg-log-record AND NOT LQDG_SANITIZE)
  set(args bash ${CMAKE_CURRENT_SOURCE_DIR}/test_deb.sh
           ${PROJECT_SOURCE_DIR}/tools/scripts/make-deb.sh ${CMAKE_BINARY_DIR})
  if(NOT CMAKE_CROSSCOMPILING)
    add_test(NAME package_deb COMMAND ${args} ${CMAKE_CURRENT_BINARY_DIR}/package_deb)
    set_tests_properties(package_deb PROPERTIES LABELS "package" SKIP_RETURN_CODE 77
                         TIMEOUT 300)
  elseif(LQDG_TARGET_SYSROOT AND LQDG_QEMU_AARCH64)
    add_test(NAME package_deb_arm64
             COMMAND ${args} ${CMAKE_CURRENT_BINARY_DIR}/package_deb_arm64 ${LQDG_QEMU_AARCH64})
    set_tests_properties(package_deb_arm64 PROPERTIES LABELS "package;aarch64"
                         SKIP_RETURN_CODE 77 TIMEOUT 600)
  endif()
endif()
