// Whole-file reads with the checks every program's file input gets (lqdg/host/text_file.hpp).
#include "lqdg/host/text_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace lqdg::host {

std::string size_text(std::size_t bytes) {
  constexpr std::size_t kKiB = 1024, kMiB = 1024 * 1024;
  if (bytes >= kMiB && bytes % kMiB == 0) return std::to_string(bytes / kMiB) + " MiB";
  if (bytes >= kKiB && bytes % kKiB == 0) return std::to_string(bytes / kKiB) + " KiB";
  return std::to_string(bytes) + (bytes == 1 ? " byte" : " bytes");
}

Result<std::string> read_text_file(const std::string& path, std::string_view what,
                                   std::size_t max_bytes) {
  const auto refuse = [&](const std::string& why) {
    return error(path + ": cannot read " + std::string(what) + ": " + why);
  };
  if (path.empty()) return error("cannot read " + std::string(what) + ": the path is empty");
  // Open first, then look at what was opened (no race between the check and the read).
  // O_NONBLOCK: opening a FIFO without a writer must not hang; it is refused below anyway.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT) return refuse("no such file");
    if (e == EACCES) return refuse("permission denied (check the file's mode and owner)");
    return refuse(std::strerror(e));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) return refuse(std::strerror(errno));
  if (S_ISDIR(st.st_mode)) return refuse("it is a directory, not a file");
  if (S_ISFIFO(st.st_mode)) return refuse("it is a FIFO (named pipe), not a regular file");
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return refuse("it is a device, not a regular file");
  if (S_ISSOCK(st.st_mode)) return refuse("it is a socket, not a regular file");
  if (!S_ISREG(st.st_mode)) return refuse("it is not a regular file");
  if (st.st_size == 0) return refuse("the file is empty");
  if (static_cast<std::size_t>(st.st_size) > max_bytes) {
    return refuse("the file is " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                  size_text(max_bytes));
  }
  // Back to blocking reads for a regular file.
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) (void)::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  std::string text;
  text.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      return refuse(std::strerror(errno));
    }
    if (n == 0) break;  // shrank while reading
    got += static_cast<std::size_t>(n);
  }
  text.resize(got);
  if (text.empty()) return refuse("the file is empty");
  char extra = 0;
  if (got == static_cast<std::size_t>(st.st_size) && ::read(fd, &extra, 1) > 0) {
    return refuse("the file grew while it was read; read it again when it is complete");
  }
  return text;
}

}  // namespace lqdg::host
