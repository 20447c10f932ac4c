#include "scv/can/e2e.hpp"

#include <sstream>

namespace scv::can {

const char* reasonName(E2EReason r) {
  switch (r) {
    case E2EReason::kOk:
      return "ok";
    case E2EReason::kDlc:
      return "dlc";
    case E2EReason::kCrc:
      return "crc";
    case E2EReason::kReserved:
      return "reserved";
    case E2EReason::kRange:
      return "range";
    case E2EReason::kRepeated:
      return "repeated";
    case E2EReason::kStale:
      return "stale";
    case E2EReason::kSkipped:
      return "skipped";
  }
  return "?";
}

E2EReason E2ECounterCheck::check(uint8_t counter) {
  counter &= 0x0F;
  resynced_ = false;
  lost_ = 0;
  if (!ref_) {
    ref_ = counter;
    chain_ = 0;
    chain_last_.reset();
    return E2EReason::kOk;
  }
  const int delta = (counter - *ref_) & 0x0F;
  if (delta == 0) return E2EReason::kRepeated;
  if (delta <= cfg_.max_delta) {
    lost_ = delta - 1;
    ref_ = counter;
    chain_ = 0;
    chain_last_.reset();
    return E2EReason::kOk;
  }
  const E2EReason why = delta <= 8 ? E2EReason::kSkipped : E2EReason::kStale;
  // Out of sequence: extend or restart the chain of such frames (a repeat within it changes nothing).
  const int chain_delta = chain_last_ ? ((counter - *chain_last_) & 0x0F) : -1;
  if (chain_delta == 0) return why;
  chain_ = (chain_delta >= 1 && chain_delta <= cfg_.max_delta) ? chain_ + 1 : 1;
  chain_last_ = counter;
  if (chain_ >= cfg_.resync_frames) {
    ref_ = counter;
    chain_ = 0;
    chain_last_.reset();
    resynced_ = true;
    return E2EReason::kOk;
  }
  return why;
}

uint64_t E2ERejections::total() const {
  uint64_t n = 0;
  for (int i = 1; i < kE2EReasonCount; ++i) n += by_reason[i];
  return n;
}

std::optional<std::string> RejectionReporter::onReject(double now, const std::string& what, E2EReason r,
                                                       uint64_t total) {
  if (last_line_ && now - *last_line_ < period_s_) {
    ++suppressed_;
    return std::nullopt;
  }
  std::ostringstream os;
  os << what << " rejected (" << reasonName(r) << "); " << total << " rejected so far";
  if (suppressed_ > 0) os << ", " << suppressed_ << " since the last report";
  suppressed_ = 0;
  last_line_ = now;
  return os.str();
}

}  // namespace scv::can
