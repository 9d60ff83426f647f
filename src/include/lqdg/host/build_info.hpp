// What a program was built from and for, for `--version` (and bug reports): the project
// version, the git revision of the source tree at build time, the CMake build type, the target
// architecture and the compiler. None of it is a path of the build machine.
#pragma once

#include <string>

namespace lqdg::host {

struct BuildInfo {
  const char* version;      ///< project(VERSION), e.g. "0.1.0"
  const char* revision;     ///< git rev-parse --short=12 HEAD, "-dirty" if modified; "unknown"
  const char* build_type;   ///< CMAKE_BUILD_TYPE (Release, RelWithDebInfo, Debug, ...)
  const char* system;       ///< the target: CMAKE_SYSTEM_PROCESSOR-linux, e.g. aarch64-linux
  const char* compiler;     ///< e.g. "GNU 12.2.0"
};

[[nodiscard]] const BuildInfo& build_info();

/// "<program> 0.1.0 (git 1234abcd5678, Release, aarch64-linux, GNU 12.2.0)".
[[nodiscard]] std::string version_line(const char* program);

}  // namespace lqdg::host
