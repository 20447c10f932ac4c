#include "scv/can/codec.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scv::can {

uint8_t crc8SaeJ1850(const uint8_t* data, size_t n) {
  uint8_t crc = 0xFF;
  for (size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int b = 0; b < 8; ++b)
      crc = (crc & 0x80) ? static_cast<uint8_t>((crc << 1) ^ 0x1D) : static_cast<uint8_t>(crc << 1);
  }
  return crc ^ 0xFF;
}

namespace {

// Raw integer range of a signal.
std::pair<double, double> rawRange(const SignalDef& s) {
  if (s.is_signed) return {-std::ldexp(1.0, s.length - 1), std::ldexp(1.0, s.length - 1) - 1.0};
  return {0.0, std::ldexp(1.0, s.length) - 1.0};
}

uint64_t mask(int length) { return length >= 64 ? ~0ULL : ((1ULL << length) - 1ULL); }

}  // namespace

uint64_t extractRaw(const uint8_t* data, const SignalDef& sig) {
  uint64_t raw = 0;
  int pos = sig.start_bit;
  for (int i = 0; i < sig.length; ++i) {
    const uint64_t bit = (data[pos / 8] >> (pos % 8)) & 1U;
    if (sig.little_endian) {
      raw |= bit << i;  // Intel: the start bit is the LSB, bits ascend
      ++pos;
    } else {
      raw |= bit << (sig.length - 1 - i);  // Motorola: the start bit is the MSB
      pos = (pos % 8 == 0) ? pos + 15 : pos - 1;
    }
  }
  return raw;
}

void insertRaw(uint8_t* data, const SignalDef& sig, uint64_t raw) {
  int pos = sig.start_bit;
  for (int i = 0; i < sig.length; ++i) {
    const int src = sig.little_endian ? i : sig.length - 1 - i;
    const uint8_t m = static_cast<uint8_t>(1U << (pos % 8));
    if ((raw >> src) & 1U)
      data[pos / 8] |= m;
    else
      data[pos / 8] &= static_cast<uint8_t>(~m);
    pos = sig.little_endian ? pos + 1 : ((pos % 8 == 0) ? pos + 15 : pos - 1);
  }
}

std::pair<double, double> physicalRange(const SignalDef& sig) {
  if (sig.minimum == 0.0 && sig.maximum == 0.0) {
    auto [lo, hi] = rawRange(sig);
    double a = lo * sig.factor + sig.offset, b = hi * sig.factor + sig.offset;
    return {std::min(a, b), std::max(a, b)};
  }
  return {sig.minimum, sig.maximum};
}

EncodedSignal encodeSignal(uint8_t* data, const SignalDef& sig, double physical) {
  EncodedSignal out;
  auto [pmin, pmax] = physicalRange(sig);
  double value = physical;
  if (!std::isfinite(value)) {
    out.invalid = true;
    value = std::clamp(0.0, pmin, pmax);
  }
  if (value < pmin) {
    value = pmin;
    out.saturated = true;
  } else if (value > pmax) {
    value = pmax;
    out.saturated = true;
  }
  double r = std::nearbyint((value - sig.offset) / sig.factor);
  auto [rmin, rmax] = rawRange(sig);
  if (r < rmin) {
    r = rmin;
    out.saturated = true;
  } else if (r > rmax) {
    r = rmax;
    out.saturated = true;
  }
  // Rounding may step just outside [min, max] (e.g. max 0.52365 at factor 1e-4): step back inside.
  if (r * sig.factor + sig.offset > pmax + 1e-12 * std::abs(pmax)) r -= (sig.factor > 0 ? 1 : -1);
  if (r * sig.factor + sig.offset < pmin - 1e-12 * std::abs(pmin)) r += (sig.factor > 0 ? 1 : -1);
  const int64_t ri = static_cast<int64_t>(r);
  out.raw = static_cast<uint64_t>(ri) & mask(sig.length);
  insertRaw(data, sig, out.raw);
  return out;
}

double decodeSignal(const uint8_t* data, const SignalDef& sig) {
  const uint64_t raw = extractRaw(data, sig);
  double r;
  if (sig.is_signed && sig.length < 64 && ((raw >> (sig.length - 1)) & 1U)) {
    r = static_cast<double>(static_cast<int64_t>(raw | ~mask(sig.length)));  // sign-extend
  } else if (sig.is_signed) {
    r = static_cast<double>(static_cast<int64_t>(raw));
  } else {
    r = static_cast<double>(raw);
  }
  return r * sig.factor + sig.offset;
}

MessageCodec::MessageCodec(const MessageDef& def) : def_(def) {}

CanFrame MessageCodec::encode(const std::map<std::string, double>& values, std::vector<std::string>* saturated,
                              std::vector<std::string>* invalid) const {
  for (const auto& [name, v] : values)
    if (!def_.findSignal(name)) throw CanConfigError("message " + def_.name + " has no signal '" + name + "'");
  CanFrame f;
  f.id = def_.id;
  f.extended = def_.extended;
  f.dlc = static_cast<uint8_t>(def_.dlc);
  for (const auto& s : def_.signals) {
    auto it = values.find(s.name);
    const EncodedSignal e = encodeSignal(f.data.data(), s, it == values.end() ? 0.0 : it->second);
    if (e.saturated && saturated && it != values.end()) saturated->push_back(s.name);
    if (e.invalid && invalid) invalid->push_back(s.name);
  }
  return f;
}

std::vector<std::pair<std::string, double>> MessageCodec::decode(const CanFrame& frame) const {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& s : def_.signals) out.emplace_back(s.name, decodeSignal(frame.data.data(), s));
  return out;
}

}  // namespace scv::can
