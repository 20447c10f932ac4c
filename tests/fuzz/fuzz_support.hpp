#pragma once
// Shared by the fuzz targets: the file a parser is given (the bench's parsers take paths, as users
// give them), the `--set` overrides carried in the same input, and how a broken contract is
// reported (abort: libFuzzer saves the input as a crash).
#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

namespace scv::fuzz {

// One scratch file per process, rewritten for every input and removed at exit. The suffix is kept
// so that a loader that derives a name from the path (the scenario's stem) sees an ordinary one.
class ScratchFile {
 public:
  explicit ScratchFile(const char* suffix) {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::string(dir && *dir ? dir : "/tmp") + "/scv-fuzz-XXXXXX" + suffix;
    fd_ = mkstemps(path_.data(), static_cast<int>(std::string_view(suffix).size()));
    if (fd_ < 0) {
      std::perror("scv fuzz: mkstemps");
      std::abort();
    }
  }
  ~ScratchFile() {
    close(fd_);
    unlink(path_.c_str());
  }
  const std::string& write(std::string_view bytes) {
    if (ftruncate(fd_, 0) != 0 || pwrite(fd_, bytes.data(), bytes.size(), 0) != static_cast<ssize_t>(bytes.size())) {
      std::perror("scv fuzz: writing the scratch file");
      std::abort();
    }
    return path_;
  }

 private:
  std::string path_;
  int fd_ = -1;
};

// A regression input whose first line is kMustReject must be refused by the parser; the line is
// removed before parsing. The expectation is checked only when SCV_FUZZ_REPLAY=1 (deploy/fuzz.sh
// replaying tests/fuzz/regressions): while fuzzing, a mutation that keeps the line may well be valid.
inline constexpr std::string_view kMustReject = "#scv-fuzz:must-reject\n";

struct Input {
  std::string_view bytes;
  bool must_reject = false;
};

inline Input input(const uint8_t* data, std::size_t size) {
  static const bool replay = [] {
    const char* r = std::getenv("SCV_FUZZ_REPLAY");
    return r && std::string_view(r) == "1";
  }();
  Input in{std::string_view(reinterpret_cast<const char*>(data), size)};
  if (in.bytes.substr(0, kMustReject.size()) == kMustReject) {
    in.bytes.remove_prefix(kMustReject.size());
    in.must_reject = replay;
  }
  return in;
}

// A property the parser promises for what it accepts does not hold: a finding.
[[noreturn]] inline void broken(const std::string& what) {
  std::fprintf(stderr, "scv fuzz: contract broken: %s\n", what.c_str());
  std::abort();
}

// Called when the parser accepted the input.
inline void accepted(const Input& in) {
  if (in.must_reject)
    broken("accepted an input that must be refused (" + std::string(kMustReject.substr(1, kMustReject.size() - 2)) +
           ")");
}

// A YAML target's input: the document, then optionally a line "--set" and one `key.path=value`
// override per line after it (at most kMaxOverrides; the rest are ignored), as `--set` passes them.
struct DocumentWithOverrides {
  std::string document;
  std::vector<std::string> overrides;
};

inline DocumentWithOverrides splitOverrides(std::string_view all) {
  constexpr std::size_t kMaxOverrides = 8;
  constexpr std::string_view kMarker = "\n--set\n";
  DocumentWithOverrides out;
  const std::size_t at = all.find(kMarker);
  out.document = std::string(all.substr(0, at == std::string_view::npos ? all.size() : at + 1));
  if (at == std::string_view::npos) return out;
  std::string_view rest = all.substr(at + kMarker.size());
  while (!rest.empty() && out.overrides.size() < kMaxOverrides) {
    const std::size_t nl = rest.find('\n');
    out.overrides.emplace_back(rest.substr(0, nl));
    rest = nl == std::string_view::npos ? std::string_view() : rest.substr(nl + 1);
  }
  return out;
}

}  // namespace scv::fuzz
