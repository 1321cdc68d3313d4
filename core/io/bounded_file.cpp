#include "core/io/bounded_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <new>

namespace railcm {
namespace {

class Descriptor {
 public:
  explicit Descriptor(int fd) : fd_(fd) {}
  ~Descriptor() {
    if (fd_ >= 0) close(fd_);
  }
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

Status read_bounded_file(const std::string& path, size_t max_bytes, std::string& out) {
  out.clear();
  // O_NONBLOCK: opening a FIFO with no writer would otherwise wait for one.
  const Descriptor fd(open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
  if (fd.get() < 0) return Status::Error("'" + path + "' cannot be opened: " + std::strerror(errno));
  struct stat st {};
  if (fstat(fd.get(), &st) != 0) return Status::Error("'" + path + "' cannot be read: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) {
    const char* what = S_ISDIR(st.st_mode)    ? "a directory"
                       : S_ISFIFO(st.st_mode) ? "a FIFO"
                       : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device"
                                                                     : "not a regular file";
    return Status::Error("'" + path + "' is " + what + ", not a regular file");
  }
  const auto size = static_cast<unsigned long long>(st.st_size);
  if (size > max_bytes) {
    return Status::TooLarge("'" + path + "' holds " + std::to_string(size) + " bytes, more than the " +
                            std::to_string(max_bytes) + " it may");
  }
  try {
    out.resize(static_cast<size_t>(size));
  } catch (const std::bad_alloc&) {
    return Status::OutOfMemory("'" + path + "': out of memory for " + std::to_string(size) + " bytes");
  }
  size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = read(fd.get(), out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Status::Error("'" + path + "' cannot be read: " + std::strerror(errno));
    if (n == 0) break;  // shrank while read: what is there
    got += static_cast<size_t>(n);
  }
  out.resize(got);
  char extra;
  if (got == size && read(fd.get(), &extra, 1) > 0) {
    return Status::Error("'" + path + "' grew while it was read");
  }
  return Status::Ok();
}

}  // namespace railcm
