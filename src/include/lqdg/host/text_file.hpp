// Input files, refused with a clear reason before anything is read into memory when they cannot
// be a sensible input.
//
//  * read_text_file: a whole file (config, scenario, design problem): not there, a directory, a
//    device, a FIFO or a socket, unreadable, empty, or larger than the caller's documented
//    limit are refused before reading.
//  * read_text_stdin: the whole of stdin (lqdg-design's problem on a pipe): a directory is
//    refused, a regular file over the limit before reading, a pipe as soon as it has sent more
//    than the limit; empty input is refused.
//  * LineInput: a log read as a stream, line by line (lqdg-candump): a regular file or a pipe,
//    FIFO or stdin, which may be endless, so there is no size limit; memory is bounded by the
//    longest line kept (`max_line`), whatever the input. Directories, devices and sockets are
//    refused when opened, an empty regular file too.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "lqdg/host/result.hpp"

namespace lqdg::host {

/// The contents of the regular file `path`. `what` names its role in the messages
/// ("config file", "scenario file"): `path: cannot read <what>: <why>`.
[[nodiscard]] Result<std::string> read_text_file(const std::string& path, std::string_view what,
                                                 std::size_t max_bytes);

/// What fstat() said about the file read_text_file opened (the same inode it read, so a check
/// of its mode or owner cannot be raced by a rename between the check and the read).
struct OpenedFileInfo {
  unsigned mode = 0;  ///< st_mode & 07777
  unsigned uid = 0;
  unsigned gid = 0;
};
/// As above, and fills `info` from the opened file once it is known to be a regular file.
[[nodiscard]] Result<std::string> read_text_file(const std::string& path, std::string_view what,
                                                 std::size_t max_bytes, OpenedFileInfo& info);

/// All of stdin, at most `max_bytes`; `what` names it in the messages ("stdin: cannot read
/// <what>: <why>").
[[nodiscard]] Result<std::string> read_text_stdin(std::string_view what, std::size_t max_bytes);

/// A text input read line by line with bounded memory.
class LineInput {
 public:
  /// Opens `path` ("-": stdin). Regular files (not empty), FIFOs and pipes are taken; a
  /// directory, a device or a socket is refused ("path: cannot read <what>: <why>"). A FIFO is
  /// opened for reading only once it is known to be one, so the open waits for a writer as a
  /// stream reader should, and a device is never opened for reading at all.
  [[nodiscard]] static Result<LineInput> open(const std::string& path, std::string_view what,
                                              std::size_t max_line);
  LineInput(LineInput&&) noexcept;
  LineInput& operator=(LineInput&&) noexcept;
  ~LineInput();

  enum class Status : unsigned char {
    line,      ///< `line` is the next line, without its '\n'
    too_long,  ///< a line longer than max_line: `line` is its first max_line bytes, the rest
               ///< was read and dropped; `length` says how long it was
    end,       ///< end of input
    error,     ///< a read failed: error_message() says why; the input ends here
  };
  /// The next line; `line` stays valid until the next call. `length` is the line's length
  /// (longer than `line` after too_long). A last line without '\n' is a line.
  Status next(std::string_view& line, std::size_t& length);
  [[nodiscard]] const std::string& error_message() const;
  [[nodiscard]] const std::string& name() const;

 private:
  struct State;
  explicit LineInput(std::unique_ptr<State> s);
  std::unique_ptr<State> s_;
};

/// "1 MiB", "16 MiB", "512 KiB", "100 bytes": a limit as the messages and --help state it.
[[nodiscard]] std::string size_text(std::size_t bytes);

}  // namespace lqdg::host
