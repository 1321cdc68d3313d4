// Reading a file named by a user or a database row, which railcm treats as untrusted: only a
// regular file (not a FIFO, a device such as /dev/zero, a directory or a socket, so that no read
// blocks or runs forever), and only up to a size fixed before anything is allocated.
#pragma once

#include <cstddef>
#include <string>

#include "core/status.hpp"

namespace railcm {

// Reads all of `path` into `out`. Fails naming the path when it cannot be opened, is not a
// regular file, or holds more than max_bytes (Status::TooLarge).
Status read_bounded_file(const std::string& path, size_t max_bytes, std::string& out);

}  // namespace railcm
