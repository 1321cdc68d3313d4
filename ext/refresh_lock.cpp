#include "ext/refresh_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>

#include "ext/sql_exec.hpp"

namespace railcm::ext {

RefreshLock::RefreshLock(const Call& call, sqlite3* db, const std::function<void()>& on_wait) {
  const char* file = sqlite3_db_filename(db, "main");
  if (!file || !*file) return;  // in memory, or a temporary database
  const std::string path = std::string(file) + "-refresh";
  // O_NOFOLLOW: a symbolic link planted beside the database is not followed.
  fd_ = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd_ < 0) {
    call.fail("cannot open the refresh lock file '" + path + "': " + std::strerror(errno), SQLITE_CANTOPEN);
  }
  struct stat st {};
  if (fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    close(fd_);
    fd_ = -1;
    call.fail("the refresh lock '" + path + "' is not a regular file", SQLITE_CANTOPEN);
  }
  bool waited = false;
  while (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK && errno != EINTR) {
      const int error = errno;
      close(fd_);
      fd_ = -1;
      call.fail("cannot lock '" + path + "': " + std::strerror(error), SQLITE_IOERR);
    }
    if (!waited && on_wait) on_wait();
    waited = true;
    if (interrupted(db)) {
      close(fd_);
      fd_ = -1;
      call.fail("interrupted while waiting for another connection's refresh of this database", SQLITE_INTERRUPT);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

RefreshLock::~RefreshLock() {
  if (fd_ >= 0) close(fd_);  // releases the lock
}

}  // namespace railcm::ext
