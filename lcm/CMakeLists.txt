# LCM message types (issue 6; docs/telemetry.md). The .lcm files here are the one source of
# both the C++ headers (lcm-gen -x, namespace lqdg_lcm) and the Java types jar lcm-spy needs
# (lcm-gen -j + javac + jar): spy matches messages by the 8-byte fingerprint lcm-gen derives
# from these definitions, so both come from the same files, at build time, into this build
# tree (<build>/lcm/cpp/lqdg_lcm/*.hpp, <build>/lcm/lqdg_lcm_types.jar).
#
# Targets:
#   lqdg::lcm_types   INTERFACE: the generated headers' include directory (as SYSTEM: lcm-gen's
#                     code is not held to lqdg_warnings) and liblcm (pkg-config "lcm", glib)
#   lqdg_lcm_python   the Python types (in "all"): <build>/lcm/python/lqdg_lcm/*.py, its
#                     directory the target property LQDG_PYTHON_DIR (tools/python/lqdg_log.py)
#   lqdg_lcm_java     the types jar (in "all"); its path is the target property LQDG_JAR.
#                     Only when Java is there (javac, jar, java and lcm.jar): without it the
#                     C++ side builds and tests as before, this target does not exist, and a
#                     STATUS message names the Debian packages that would add it.
# Cache variables other directories use: LQDG_JAVA, LQDG_JAVAC, LQDG_JAR_TOOL, LQDG_LCM_JAVA_JAR.
# Each counts as missing unless it names an existing file, so that a configure with e.g.
# -DLQDG_JAVAC=/nonexistent builds as on a machine without a JDK.

set(LQDG_LCM_TYPE_NAMES telemetry_t event_t sil_truth_t stats_t command_t command_ack_t)

# Required tools (the C++ headers and liblcm), each named with the Debian package that
# provides it.
find_program(LQDG_LCM_GEN lcm-gen)
if(NOT LQDG_LCM_GEN)
  message(FATAL_ERROR "lcm-gen not found: it generates the LCM message types (lcm/*.lcm). "
                      "Install the Debian package liblcm-bin (apt-get install liblcm-bin).")
endif()
find_package(PkgConfig)
if(NOT PKG_CONFIG_FOUND)
  message(FATAL_ERROR "pkg-config not found: it locates liblcm. Install the Debian package "
                      "pkgconf (apt-get install pkgconf).")
endif()
pkg_check_modules(LQDG_LCM QUIET IMPORTED_TARGET GLOBAL lcm)
if(NOT LQDG_LCM_FOUND)
  message(FATAL_ERROR "pkg-config cannot resolve \"lcm\" (liblcm and the glib it needs). "
                      "Install the Debian packages liblcm-dev and libglib2.0-dev "
                      "(apt-get install liblcm-dev libglib2.0-dev; lcm.pc needs glib-2.0 but "
                      "liblcm-dev does not pull it in).")
endif()

# Optional: the Java types jar for lcm-spy (and the tests in tests/lcm/ that run Java).
find_program(LQDG_JAVAC javac)
find_program(LQDG_JAR_TOOL jar)
find_program(LQDG_JAVA java)
find_file(LQDG_LCM_JAVA_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
set(lqdg_java_missing "")   # what is not there
set(lqdg_java_packages "")  # the Debian packages that provide it
foreach(tool LQDG_JAVAC LQDG_JAR_TOOL LQDG_JAVA)
  if(NOT ${tool} OR NOT EXISTS "${${tool}}")
    list(APPEND lqdg_java_missing "javac, jar or java")
    list(APPEND lqdg_java_packages default-jdk-headless)
    break()
  endif()
endforeach()
if(NOT LQDG_LCM_JAVA_JAR OR NOT EXISTS "${LQDG_LCM_JAVA_JAR}")
  list(APPEND lqdg_java_missing "/usr/share/java/lcm.jar")
  list(APPEND lqdg_java_packages liblcm-java)
endif()
set_property(GLOBAL PROPERTY LQDG_JAVA_PACKAGES_MISSING "${lqdg_java_packages}")  # tests/lcm
if(lqdg_java_missing)
  list(JOIN lqdg_java_missing "; " missing)
  list(JOIN lqdg_java_packages " " packages)
  message(STATUS "LCM Java types jar for lcm-spy not built (not found: ${missing}). The C++ "
                 "types and their tests do not need it; to build it, install the Debian "
                 "packages ${packages} (apt-get install ${packages}).")
endif()

set(lcm_files "")
set(lcm_hpp "")
set(lcm_java "")
set(cpp_dir "${CMAKE_CURRENT_BINARY_DIR}/cpp")
set(java_dir "${CMAKE_CURRENT_BINARY_DIR}/java")
set(classes_dir "${CMAKE_CURRENT_BINARY_DIR}/classes")
set(types_jar "${CMAKE_CURRENT_BINARY_DIR}/lqdg_lcm_types.jar")
foreach(t IN LISTS LQDG_LCM_TYPE_NAMES)
  list(APPEND lcm_files "${CMAKE_CURRENT_SOURCE_DIR}/${t}.lcm")
  list(APPEND lcm_hpp "${cpp_dir}/lqdg_lcm/${t}.hpp")
  list(APPEND lcm_java "${java_dir}/lqdg_lcm/${t}.java")
endforeach()

# C++ headers.
add_custom_command(
  OUTPUT ${lcm_hpp}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${cpp_dir}"
  COMMAND "${LQDG_LCM_GEN}" -x --cpp-hpath "${cpp_dir}" ${lcm_files}
  DEPENDS ${lcm_files}
  COMMENT "lcm-gen -x: C++ headers for lcm/*.lcm"
  VERBATIM)
add_custom_target(lqdg_lcm_cpp DEPENDS ${lcm_hpp})

add_library(lqdg_lcm_types INTERFACE)
add_library(lqdg::lcm_types ALIAS lqdg_lcm_types)
target_include_directories(lqdg_lcm_types SYSTEM INTERFACE "${cpp_dir}")
target_link_libraries(lqdg_lcm_types INTERFACE PkgConfig::LQDG_LCM)
# Followed transitively: whatever links lqdg::lcm_types waits for the headers.
add_dependencies(lqdg_lcm_types lqdg_lcm_cpp)

# Python types (lcm-gen -p, package lqdg_lcm in <build>/lcm/python): what tools/python/lqdg_log.py
# decodes a recorded log with. Plain Python (struct): generating them needs nothing but lcm-gen;
# reading a log needs the PyPI lcm package (tools/python/requirements.txt).
set(py_dir "${CMAKE_CURRENT_BINARY_DIR}/python")
set(lcm_py "")
foreach(t IN LISTS LQDG_LCM_TYPE_NAMES)
  list(APPEND lcm_py "${py_dir}/lqdg_lcm/${t}.py")
endforeach()
add_custom_command(
  OUTPUT ${lcm_py}
  COMMAND ${CMAKE_COMMAND} -E rm -rf "${py_dir}"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${py_dir}"
  COMMAND "${LQDG_LCM_GEN}" -p --ppath "${py_dir}" ${lcm_files}
  DEPENDS ${lcm_files}
  COMMENT "lcm-gen -p: Python types for lcm/*.lcm"
  VERBATIM)
add_custom_target(lqdg_lcm_python ALL DEPENDS ${lcm_py})
set_target_properties(lqdg_lcm_python PROPERTIES LQDG_PYTHON_DIR "${py_dir}")
# Installed where Debian keeps pure Python modules (/usr/lib/python3/dist-packages/lqdg_lcm in
# the package): `import lqdg_lcm` with the system python3, for the operator's own decoders.
install(DIRECTORY "${py_dir}/lqdg_lcm" DESTINATION lib/python3/dist-packages
        FILES_MATCHING PATTERN "*.py")

# Java types jar (for lcm-spy: tools/lcm-spy puts it on the CLASSPATH).
if(NOT lqdg_java_missing)
  add_custom_command(
    OUTPUT "${types_jar}"
    COMMAND ${CMAKE_COMMAND} -E rm -rf "${java_dir}" "${classes_dir}"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${java_dir}" "${classes_dir}"
    COMMAND "${LQDG_LCM_GEN}" -j --jpath "${java_dir}" ${lcm_files}
    COMMAND "${LQDG_JAVAC}" -encoding UTF-8 -nowarn -Xlint:none -cp "${LQDG_LCM_JAVA_JAR}"
            -d "${classes_dir}" ${lcm_java}
    COMMAND "${LQDG_JAR_TOOL}" cf "${types_jar}" -C "${classes_dir}" .
    DEPENDS ${lcm_files}
    COMMENT "lcm-gen -j + javac + jar: ${types_jar}"
    VERBATIM)
  add_custom_target(lqdg_lcm_java ALL DEPENDS "${types_jar}")
  set_target_properties(lqdg_lcm_java PROPERTIES LQDG_JAR "${types_jar}")
  # For lcm-spy on the operator's machine (tools/lcm-spy --jar, docs/telemetry.md).
  include(GNUInstallDirs)
  install(FILES "${types_jar}" DESTINATION ${CMAKE_INSTALL_DATADIR}/java
          RENAME lqdg-lcm-types.jar)
endif()

# The message definitions themselves, for the operator's own decoders (lcm-gen -p, -j, ...):
# <datadir>/lqdg/lcm/*.lcm (/usr/share/lqdg/lcm in the package).
include(GNUInstallDirs)
list(TRANSFORM LQDG_LCM_TYPE_NAMES APPEND .lcm OUTPUT_VARIABLE lqdg_lcm_files)
install(FILES ${lqdg_lcm_files} DESTINATION ${CMAKE_INSTALL_DATADIR}/lqdg/lcm)
