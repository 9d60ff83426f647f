// Install-relative lookup of shipped files (lqdg/host/install_paths.hpp).
#include "lqdg/host/install_paths.hpp"

#include <system_error>

#ifndef LQDG_INSTALL_SYSCONFDIR
#error "LQDG_INSTALL_SYSCONFDIR must be defined by the build (CMAKE_INSTALL_FULL_SYSCONFDIR)"
#endif
#ifndef LQDG_INSTALL_DATADIR
#error "LQDG_INSTALL_DATADIR must be defined by the build (CMAKE_INSTALL_FULL_DATADIR)"
#endif

namespace lqdg::host {
namespace {

namespace fs = std::filesystem;

/// The first existing path of the two, links resolved; else `fallback`.
std::string first_existing(const fs::path& a, const fs::path& b, const fs::path& fallback) {
  for (const fs::path& p : {a, b}) {
    std::error_code ec;
    if (!p.empty() && fs::exists(p, ec)) {
      const fs::path real = fs::weakly_canonical(p, ec);
      return (ec ? p : real).string();
    }
  }
  return fallback.string();
}

}  // namespace

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

std::string default_config_path() {
  const fs::path dir = executable_dir();
  const fs::path local = dir.empty() ? fs::path() : dir.parent_path() / "etc" / "lqdg" / "rig.toml";
  const fs::path installed = fs::path(LQDG_INSTALL_SYSCONFDIR) / "lqdg" / "rig.toml";
  return first_existing(local, installed, installed);
}

std::string data_path(std::string_view name) {
  const fs::path dir = executable_dir();
  const fs::path local = dir.empty() ? fs::path() : dir.parent_path() / "share" / "lqdg" / name;
  const fs::path installed = fs::path(LQDG_INSTALL_DATADIR) / "lqdg" / name;
  return first_existing(local, installed, local.empty() ? installed : local);
}

}  // namespace lqdg::host
