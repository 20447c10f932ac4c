#include "scv/common/line_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace scv::common {

LineFile::LineFile(const std::string& path, std::chrono::milliseconds flush_interval)
    : path_(path), flush_interval_(flush_interval) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno));
}

LineFile::~LineFile() { close(); }

bool LineFile::writeLine(std::string_view line) {
  std::lock_guard lk(m_);
  if (fd_ < 0 || !error_.empty()) return false;
  const auto now = std::chrono::steady_clock::now();
  if (buf_.empty()) oldest_ = now;
  buf_.append(line);
  buf_ += '\n';
  ++buffered_lines_;
  if (now - oldest_ >= flush_interval_ || buf_.size() >= kMaxBuffered) return flushLocked();
  return true;
}

bool LineFile::flush() {
  std::lock_guard lk(m_);
  return flushLocked();
}

bool LineFile::flushIfDue() {
  std::lock_guard lk(m_);
  if (!buf_.empty() && std::chrono::steady_clock::now() - oldest_ >= flush_interval_) return flushLocked();
  return error_.empty();
}

bool LineFile::close() {
  std::lock_guard lk(m_);
  const bool ok = flushLocked();
  if (fd_ >= 0 && ::close(fd_) != 0 && ok) {
    // close(2) may report a deferred write error (network file systems); then nothing is lost
    // that this process knows of, but the file is not what was recorded
    error_ = path_ + ": " + std::strerror(errno);
  }
  fd_ = -1;
  return error_.empty();
}

bool LineFile::failed() const {
  std::lock_guard lk(m_);
  return !error_.empty();
}

std::string LineFile::error() const {
  std::lock_guard lk(m_);
  return error_;
}

uint64_t LineFile::lines() const {
  std::lock_guard lk(m_);
  return written_lines_ + buffered_lines_;
}

bool LineFile::flushLocked() {
  if (!error_.empty()) return false;
  if (fd_ < 0 || buf_.empty()) return true;
  size_t done = 0;
  int err = 0;
  while (done < buf_.size()) {
    const ssize_t n = ::write(fd_, buf_.data() + done, buf_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : EIO;
      break;
    }
    done += static_cast<size_t>(n);
  }
  if (done == buf_.size()) {
    written_bytes_ += done;
    written_lines_ += buffered_lines_;
    buf_.clear();
    buffered_lines_ = 0;
    return true;
  }
  // A short write: keep the whole lines that reached the file, cut the torn one off.
  const size_t whole = done == 0 ? 0 : buf_.rfind('\n', done - 1) + 1;  // npos + 1 == 0: none whole
  written_lines_ += static_cast<uint64_t>(std::count(buf_.begin(), buf_.begin() + whole, '\n'));
  written_bytes_ += whole;
  error_ = path_ + ": " + std::strerror(err);
  if (whole != done && ::ftruncate(fd_, static_cast<off_t>(written_bytes_)) != 0)
    error_ += std::string(" (and the torn last line could not be cut off: ") + std::strerror(errno) + ")";
  buf_.clear();
  buf_.shrink_to_fit();
  buffered_lines_ = 0;
  return false;
}

void writeWholeFile(const std::string& path, std::string_view text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
  size_t done = 0;
  int err = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : EIO;
      break;
    }
    done += static_cast<size_t>(n);
  }
  struct stat st {};
  const bool regular = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
  if (::close(fd) != 0 && !err) err = errno;
  if (err) {
    if (regular) ::unlink(path.c_str());  // never a device or pipe named as the output
    throw std::runtime_error(path + ": " + std::strerror(err));
  }
}

}  // namespace scv::common
