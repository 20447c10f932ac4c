#pragma once
// End-to-end protection of the bench's CAN frames (AUTOSAR E2E Profile 1 style, docs/can.md "E2E"):
// every protected frame carries a 4-bit AliveCounter and a Crc8 computed over the message's 16-bit
// data ID (low byte, then high byte; not transmitted) followed by every other data byte, so a frame
// of one message cannot pass as another. A receiver accepts a frame only if
//   1. its DLC is the DBC's and it is not RTR,
//   2. its Crc8 matches (data ID included),
//   3. every bit no DBC signal covers (reserved) is 0,
//   4. every signal is inside its DBC [min, max],
//   5. its counter passes the counter rule (E2ECounterCheck).
// The first failing check is the frame's rejection reason; rejected frames never change the
// receiver's counter reference (except the resynchronisation below).
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace scv::can {

// Why a frame was rejected (kOk: accepted). Order = order of the checks. Values are also sent in
// ACT_FB.CmdRejectReason (the servo's reason for the last rejected command).
enum class E2EReason : uint8_t {
  kOk = 0,
  kDlc = 1,       // wrong DLC or RTR
  kCrc = 2,       // CRC mismatch (also: a frame of another message, i.e. another data ID)
  kReserved = 3,  // a reserved bit is set
  kRange = 4,     // a signal outside its DBC range
  kRepeated = 5,  // counter delta 0: the same counter again (frozen or replayed sender)
  kStale = 6,     // counter behind the reference (delta 9..15): an old frame
  kSkipped = 7,   // counter too far ahead (delta max_delta+1..8): too many frames lost
};
inline constexpr int kE2EReasonCount = 8;
const char* reasonName(E2EReason r);  // "ok", "dlc", "crc", "reserved", "range", "repeated", "stale", "skipped"

struct E2EConfig {
  // accepted counter deltas 1..max_delta (delta > 1: delta - 1 frames lost); 1..7
  int max_delta = 2;
  // consecutive out-of-sequence frames, in sequence with each other, that re-establish the
  // reference (the last of them is accepted); >= 2
  int resync_frames = 3;
};

// The counter rule, for frames that passed checks 1-4. delta = (counter - reference) mod 16:
//   no reference (first frame, or after reset()): accepted, becomes the reference;
//   delta 0: rejected kRepeated; 1..max_delta: accepted (reference = counter);
//   max_delta+1..8: rejected kSkipped; 9..15: rejected kStale.
// Resynchronisation: a sender that restarted (or lost more than max_delta frames) is out of
// sequence for good, so resync_frames consecutive rejected-for-sequence frames whose counters are
// in sequence with each other (delta 1..max_delta from the previous such frame) re-establish the
// sequence: the last of them is accepted (resynchronised) and becomes the reference. An accepted
// frame breaks such a chain, so single injected stale frames between good ones never resynchronise.
// Repeated frames neither break nor extend it.
class E2ECounterCheck {
 public:
  explicit E2ECounterCheck(E2EConfig cfg = {}) : cfg_(cfg) {}
  E2EReason check(uint8_t counter);  // kOk, kRepeated, kStale or kSkipped
  void reset() { ref_.reset(), chain_ = 0, chain_last_.reset(); }
  bool lastWasResync() const { return resynced_; }
  int lastLost() const { return lost_; }  // frames lost before the last accepted one (delta - 1)
  const std::optional<uint8_t>& reference() const { return ref_; }
  const E2EConfig& config() const { return cfg_; }

 private:
  E2EConfig cfg_;
  std::optional<uint8_t> ref_;
  std::optional<uint8_t> chain_last_;
  int chain_ = 0;
  bool resynced_ = false;
  int lost_ = 0;
};

// Per-reason counts of rejected frames, and the resynchronisations.
struct E2ERejections {
  std::array<uint64_t, kE2EReasonCount> by_reason{};  // index: E2EReason (kOk unused)
  uint64_t resyncs = 0;
  uint64_t lost = 0;  // frames missing before accepted ones (delta - 1 summed)
  uint64_t total() const;
  uint64_t count(E2EReason r) const { return by_reason[static_cast<int>(r)]; }
  void add(E2EReason r) { ++by_reason[static_cast<int>(r)]; }
};

// One log line per rejection, rate-limited: the first rejection is reported at once; later ones
// at most once per `period_s`, with how many were rejected since the last line.
class RejectionReporter {
 public:
  explicit RejectionReporter(double period_s = 1.0) : period_s_(period_s) {}
  // Returns the line to print (without prefix), or nothing when suppressed.
  std::optional<std::string> onReject(double now, const std::string& what, E2EReason r, uint64_t total);

 private:
  double period_s_;
  std::optional<double> last_line_;
  uint64_t suppressed_ = 0;
};

}  // namespace scv::can
