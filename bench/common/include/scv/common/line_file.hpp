#pragma once
// A recording written in whole lines (the CSVs of `scvbench run` and `closed-loop`), from any
// thread. Lines are buffered in memory and written by write(2) when the oldest buffered line is
// `flush_interval` old (checked on every writeLine() and by flushIfDue(), which a recorder calls
// from a timer so that rarely written files follow the same interval) or when kMaxBuffered bytes
// are buffered (a fast writer, `scvbench closed-loop`, keeps its memory bounded), and on
// flush()/close().
//
// Every write is checked. On the first error (a full disk, an I/O error) the file is truncated
// back to its last complete line, so that it always ends on a whole line, the error is kept
// ("<path>: No space left on device") and every later line is dropped: what was recorded before
// the error stays valid, and the caller ends the run naming the file.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>

namespace scv::common {

class LineFile {
 public:
  static constexpr std::size_t kMaxBuffered = 64 * 1024;
  // Creates or truncates `path` (close-on-exec: not inherited by child processes). Throws
  // std::runtime_error naming the path and the reason if it cannot be created.
  LineFile(const std::string& path, std::chrono::milliseconds flush_interval = std::chrono::milliseconds(200));
  ~LineFile();
  LineFile(const LineFile&) = delete;
  LineFile& operator=(const LineFile&) = delete;

  // One line (without its newline). False once the file has failed (the line is dropped).
  bool writeLine(std::string_view line);
  // Writes what is buffered; false once failed.
  bool flush();
  // flush() if the oldest buffered line is at least flush_interval old.
  bool flushIfDue();
  // Flushes and closes; false once failed. Later writes are dropped.
  bool close();

  bool failed() const;
  // "" or "<path>: <reason>" of the first error.
  std::string error() const;
  // Lines accepted and not lost by an error: on disk or still buffered.
  uint64_t lines() const;
  const std::string& path() const { return path_; }

 private:
  bool flushLocked();
  std::string path_;
  std::chrono::milliseconds flush_interval_;
  mutable std::mutex m_;
  int fd_ = -1;
  std::string buf_;                                 // whole lines not yet written
  uint64_t buffered_lines_ = 0;                     // lines in buf_
  uint64_t written_lines_ = 0;                      // complete lines on disk
  uint64_t written_bytes_ = 0;                      // = file size: always at the end of a complete line
  std::chrono::steady_clock::time_point oldest_{};  // when the first line of buf_ was written
  std::string error_;
};

// Writes `text` as the whole content of `path` (created or truncated, close-on-exec); throws
// std::runtime_error "<path>: <reason>" if it cannot, after removing what was partly written (a
// torn summary or scenario would read as a different document).
void writeWholeFile(const std::string& path, std::string_view text);

}  // namespace scv::common
