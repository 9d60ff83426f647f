// Where the programs find the files they ship, relative to the executable itself, so that no
// path of the build machine is compiled into a program:
//
//   <exe dir>/../etc/lqdg/rig.toml          the build tree (a link to config/rig.toml, made by
//                                           CMake) or a relocated install
//   LQDG_INSTALL_SYSCONFDIR/lqdg/rig.toml   the installed default (/etc/lqdg/rig.toml from the
//                                           Debian package)
//   <exe dir>/../share/lqdg/<name>          data: plot_sil.py, scenarios/ (the build tree links
//                                           them; an install puts them in <prefix>/share/lqdg)
//   LQDG_INSTALL_DATADIR/lqdg/<name>
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace lqdg::host {

/// The directory of the running executable (/proc/self/exe), or empty if it cannot be found.
[[nodiscard]] std::filesystem::path executable_dir();

/// The default rig configuration: the first candidate above that exists (with links
/// resolved, so a message names the real file), else the installed path.
[[nodiscard]] std::string default_config_path();

/// A shipped data file or directory (`name` relative to share/lqdg): the first candidate that
/// exists, else the one next to the executable.
[[nodiscard]] std::string data_path(std::string_view name);

}  // namespace lqdg::host
