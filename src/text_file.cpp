// Whole-file reads with the checks every program's file input gets (lqdg/host/text_file.hpp).
#include "lqdg/host/text_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "lqdg/host/text_format.hpp"

namespace lqdg::host {

std::string size_text(std::size_t bytes) {
  constexpr std::size_t kKiB = 1024, kMiB = 1024 * 1024;
  if (bytes >= kMiB && bytes % kMiB == 0) return std::to_string(bytes / kMiB) + " MiB";
  if (bytes >= kKiB && bytes % kKiB == 0) return std::to_string(bytes / kKiB) + " KiB";
  return std::to_string(bytes) + (bytes == 1 ? " byte" : " bytes");
}

namespace {

/// The reason an open() or stat() failed, as the messages give it.
std::string open_failure(int e) {
  if (e == ENOENT) return "no such file";
  if (e == EACCES) return "permission denied (check the file's mode and owner)";
  return std::strerror(e);
}

/// Why a file of this type is not a text input (nullptr: a regular file; FIFOs only when
/// `streams` are acceptable).
const char* not_a_text_file(mode_t mode, bool streams) {
  if (S_ISDIR(mode)) return "it is a directory, not a file";
  if (S_ISFIFO(mode)) return streams ? nullptr : "it is a FIFO (named pipe), not a regular file";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "it is a device, not a regular file";
  if (S_ISSOCK(mode)) return "it is a socket, not a regular file";
  if (!S_ISREG(mode)) return "it is not a regular file";
  return nullptr;
}

}  // namespace

Result<std::string> read_text_file(const std::string& path, std::string_view what,
                                   std::size_t max_bytes) {
  OpenedFileInfo info;
  return read_text_file(path, what, max_bytes, info);
}

Result<std::string> read_text_file(const std::string& path, std::string_view what,
                                   std::size_t max_bytes, OpenedFileInfo& info) {
  const auto refuse = [&](const std::string& why) {
    return error(quoted_path(path) + ": cannot read " + std::string(what) + ": " + why);
  };
  if (path.empty()) return error("cannot read " + std::string(what) + ": the path is empty");
  // Open first, then look at what was opened (no race between the check and the read).
  // O_NONBLOCK: opening a FIFO without a writer must not hang; it is refused below anyway.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) return refuse(open_failure(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) return refuse(std::strerror(errno));
  if (const char* why = not_a_text_file(st.st_mode, false)) return refuse(why);
  info.mode = static_cast<unsigned>(st.st_mode & 07777);
  info.uid = static_cast<unsigned>(st.st_uid);
  info.gid = static_cast<unsigned>(st.st_gid);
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

Result<std::string> read_text_stdin(std::string_view what, std::size_t max_bytes) {
  const auto refuse = [&](const std::string& why) {
    return error("stdin: cannot read " + std::string(what) + ": " + why);
  };
  struct stat st {};
  if (::fstat(STDIN_FILENO, &st) != 0) return refuse(std::strerror(errno));
  if (S_ISDIR(st.st_mode)) return refuse("it is a directory");
  if (S_ISREG(st.st_mode) && static_cast<std::size_t>(st.st_size) > max_bytes) {
    return refuse("the input is " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                  size_text(max_bytes));
  }
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      return refuse(std::strerror(errno));
    }
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > max_bytes) {
      return refuse("the input is more than the limit of " + size_text(max_bytes));
    }
    text.append(buf, static_cast<std::size_t>(n));
  }
  if (text.empty()) return refuse("the input is empty");
  return text;
}

// ---- LineInput ----------------------------------------------------------------------------

struct LineInput::State {
  int fd = -1;
  bool owned = false;
  std::string name;
  std::size_t max_line = 0;
  std::vector<char> buf;
  std::size_t begin = 0, end = 0;  ///< the unread bytes: buf[begin, end)
  bool eof = false;
  bool dropping = false;  ///< inside a line longer than max_line: its start is in `carry`
  std::string carry;
  std::size_t total = 0;  ///< length of the line being dropped so far
  std::string error;

  ~State() {
    if (owned && fd >= 0) ::close(fd);
  }
};

LineInput::LineInput(std::unique_ptr<State> s) : s_(std::move(s)) {}
LineInput::LineInput(LineInput&&) noexcept = default;
LineInput& LineInput::operator=(LineInput&&) noexcept = default;
LineInput::~LineInput() = default;

const std::string& LineInput::error_message() const { return s_->error; }
const std::string& LineInput::name() const { return s_->name; }

Result<LineInput> LineInput::open(const std::string& path, std::string_view what,
                                  std::size_t max_line) {
  auto s = std::make_unique<State>();
  s->max_line = max_line;
  s->buf.resize(std::max<std::size_t>(65536, 2 * max_line + 2));
  const bool is_stdin = path == "-";
  s->name = is_stdin ? "stdin" : quoted_path(path);
  const auto refuse = [&](const std::string& why) {
    return error(s->name + ": cannot read " + std::string(what) + ": " + why);
  };
  struct stat st {};
  if (is_stdin) {
    s->fd = STDIN_FILENO;
    if (::fstat(s->fd, &st) != 0) return refuse(std::strerror(errno));
    // stdin may be a pipe, a terminal or a socket: anything that streams; not a directory.
    if (S_ISDIR(st.st_mode)) return refuse("it is a directory");
    if (S_ISREG(st.st_mode) && st.st_size == 0) return refuse("the input is empty");
    return LineInput(std::move(s));
  }
  if (path.empty()) return error("cannot read " + std::string(what) + ": the path is empty");
  // Look before opening: opening a device can have effects of its own.
  if (::stat(path.c_str(), &st) != 0) return refuse(open_failure(errno));
  if (const char* why = not_a_text_file(st.st_mode, true)) return refuse(why);
  s->fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);  // a FIFO: waits for a writer
  if (s->fd < 0) return refuse(open_failure(errno));
  s->owned = true;
  struct stat opened {};
  if (::fstat(s->fd, &opened) != 0) return refuse(std::strerror(errno));
  if (opened.st_dev != st.st_dev || opened.st_ino != st.st_ino) {
    return refuse("the file was replaced while it was opened; open it again");
  }
  if (S_ISREG(opened.st_mode) && opened.st_size == 0) return refuse("the file is empty");
  return LineInput(std::move(s));
}

LineInput::Status LineInput::next(std::string_view& line, std::size_t& length) {
  State& s = *s_;
  for (;;) {
    char* const from = s.buf.data() + s.begin;
    const std::size_t avail = s.end - s.begin;
    const auto* nl = static_cast<const char*>(std::memchr(from, '\n', avail));
    if (nl != nullptr) {
      const auto n = static_cast<std::size_t>(nl - from);
      s.begin += n + 1;
      if (s.dropping) {
        s.dropping = false;
        line = s.carry;
        length = s.total + n;
        return Status::too_long;
      }
      line = std::string_view(from, std::min(n, s.max_line));
      length = n;
      return n > s.max_line ? Status::too_long : Status::line;
    }
    // No end of line in the buffer: keep what there is of this line, then read on.
    if (s.dropping) {
      s.total += avail;
      s.begin = s.end = 0;
    } else if (avail > s.max_line) {
      s.carry.assign(from, s.max_line);
      s.total = avail;
      s.dropping = true;
      s.begin = s.end = 0;
    } else {
      std::memmove(s.buf.data(), from, avail);
      s.begin = 0;
      s.end = avail;
    }
    if (s.eof) {
      if (s.dropping) {
        s.dropping = false;
        line = s.carry;
        length = s.total;
        return Status::too_long;
      }
      if (s.end > s.begin) {  // a last line without its '\n'
        line = std::string_view(s.buf.data() + s.begin, s.end - s.begin);
        length = line.size();
        s.begin = s.end;
        return Status::line;
      }
      return s.error.empty() ? Status::end : Status::error;
    }
    const ssize_t got = ::read(s.fd, s.buf.data() + s.end, s.buf.size() - s.end);
    if (got < 0) {
      if (errno == EINTR) continue;
      s.error = s.name + ": read failed: " + std::strerror(errno);
      s.eof = true;  // what was read is still delivered, then Status::error
      continue;
    }
    if (got == 0) {
      s.eof = true;
      continue;
    }
    s.end += static_cast<std::size_t>(got);
  }
}

}  // namespace lqdg::host
