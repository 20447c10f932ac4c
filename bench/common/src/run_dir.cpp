#include "scv/common/run_dir.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <system_error>
#include <vector>

#include "scv/common/config.hpp"

namespace fs = std::filesystem;

namespace scv::common {

namespace {

// The files every kind of run writes first or last: their presence marks a directory as a run's.
constexpr const char* kMarkers[] = {"scenario.resolved.yaml", "summary.json"};

bool isBenchFile(const fs::path& p, bool in_logs) {
  const std::string name = p.filename().string();
  if (in_logs) return p.extension() == ".log";
  if (p.extension() == ".csv") return true;
  for (const char* m : kMarkers)
    if (name == m) return true;
  return name == "can.log" || name == SummaryReserve::kFile;
}

[[noreturn]] void refuse(const fs::path& dir, const std::string& why) { throw ConfigError(dir.string(), "", 0, why); }

}  // namespace

void prepareRunDir(const fs::path& dir) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(fs::status(dir, ec))) refuse(dir, "--out exists and is not a directory");
    bool marked = false, empty = true;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      empty = false;
      for (const char* m : kMarkers)
        if (e.path().filename() == m) marked = true;
    }
    if (ec) refuse(dir, "cannot read the directory: " + ec.message());
    if (!empty && !marked)
      refuse(dir,
             "--out is a non-empty directory that is not a run directory of the bench (no scenario.resolved.yaml "
             "or summary.json): choose a new or empty directory");
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file(ec) && isBenchFile(e.path(), false)) stale.push_back(e.path());
    if (fs::is_directory(dir / "logs", ec))
      for (const auto& e : fs::directory_iterator(dir / "logs", ec))
        if (e.is_regular_file(ec) && isBenchFile(e.path(), true)) stale.push_back(e.path());
    for (const auto& p : stale)
      if (!fs::remove(p, ec) && ec) refuse(dir, "cannot remove " + p.string() + " of an earlier run: " + ec.message());
  }
  fs::create_directories(dir, ec);
  if (ec) refuse(dir, "cannot create the run directory: " + ec.message());
}

SummaryReserve::SummaryReserve(const fs::path& dir, std::size_t bytes) : path_(dir / kFile) {
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return;
  reserved_ = ::posix_fallocate(fd, 0, static_cast<off_t>(bytes)) == 0;
  ::close(fd);
  if (!reserved_) ::unlink(path_.c_str());
}

SummaryReserve::~SummaryReserve() { release(); }

void SummaryReserve::release() {
  ::unlink(path_.c_str());
  reserved_ = false;
}

}  // namespace scv::common
