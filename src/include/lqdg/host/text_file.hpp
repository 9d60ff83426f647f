// Reading a whole input file, refused with a clear reason before anything is read into memory
// when it cannot be a sensible input: not there, a directory, a device, a FIFO or a socket,
// unreadable, empty, or larger than the caller's documented limit.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "lqdg/host/result.hpp"

namespace lqdg::host {

/// The contents of the regular file `path`. `what` names its role in the messages
/// ("config file", "scenario file"): `path: cannot read <what>: <why>`.
[[nodiscard]] Result<std::string> read_text_file(const std::string& path, std::string_view what,
                                                 std::size_t max_bytes);

/// "1 MiB", "16 MiB", "512 KiB", "100 bytes": a limit as the messages and --help state it.
[[nodiscard]] std::string size_text(std::size_t bytes);

}  // namespace lqdg::host
