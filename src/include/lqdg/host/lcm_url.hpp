// LCM URL helpers shared by every LCM subscriber of the project (the command reader, the log
// recorder). String work only: no liblcm, no I/O.
#pragma once

#include <cstddef>
#include <string>

namespace lqdg::host {

/// `url` asking the kernel for a receive buffer (SO_RCVBUF, liblcm's recv_buf_size option) of
/// `bytes`: appended to a udpm:// URL that does not name recv_buf_size itself; any other URL,
/// a URL that names it, or bytes == 0 (the system's default) is returned as it is. The kernel
/// grants at most net.core.rmem_max, and liblcm warns when it gets less than it asked.
[[nodiscard]] inline std::string with_recv_buf_size(const std::string& url, std::size_t bytes) {
  if (bytes == 0 || url.rfind("udpm://", 0) != 0 ||
      url.find("recv_buf_size=") != std::string::npos) {
    return url;
  }
  return url + (url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=" +
         std::to_string(bytes);
}

}  // namespace lqdg::host
