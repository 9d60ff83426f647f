// The build's identity (build_info.hpp). LQDG_GIT_REVISION comes from the header the build
// regenerates each time (tools/cmake/build_info.cmake); the rest from the configure step.
#include "lqdg/host/build_info.hpp"

#include "lqdg_build_info.hpp"

#if !defined(LQDG_VERSION) || !defined(LQDG_BUILD_TYPE) || !defined(LQDG_SYSTEM) || \
    !defined(LQDG_COMPILER)
#error "src/CMakeLists.txt defines LQDG_VERSION, LQDG_BUILD_TYPE, LQDG_SYSTEM and LQDG_COMPILER"
#endif

namespace lqdg::host {

const BuildInfo& build_info() {
  static const BuildInfo info{LQDG_VERSION, LQDG_GIT_REVISION, LQDG_BUILD_TYPE, LQDG_SYSTEM,
                              LQDG_COMPILER};
  return info;
}

std::string version_line(const char* program) {
  const BuildInfo& b = build_info();
  return std::string(program) + " " + b.version + " (git " + b.revision + ", " + b.build_type +
         ", " + b.system + ", " + b.compiler + ")";
}

}  // namespace lqdg::host
