#include "scara/hw/robot_link.h"

#include <bit>
#include <cmath>
#include <cstring>

#include <zlib.h>

namespace scara::link {

namespace {

constexpr std::array<std::uint8_t, 4> kStateMagic = {'S', 'C', 'R', 'S'};
constexpr std::array<std::uint8_t, 4> kCommandMagic = {'S', 'C', 'R', 'C'};

// Little-endian writes and reads at a byte offset (the host's order does not matter: bytes are assembled).
class Writer {
 public:
  explicit Writer(std::uint8_t* out) : out_(out) {}
  void Bytes(const std::array<std::uint8_t, 4>& b) {
    std::memcpy(out_ + at_, b.data(), 4);
    at_ += 4;
  }
  template <typename U>
  void Unsigned(U v) {
    for (std::size_t i = 0; i < sizeof(U); ++i) out_[at_++] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void Double(double v) { Unsigned(std::bit_cast<std::uint64_t>(v)); }
  void Crc() { Unsigned(Crc32({out_, at_})); }

 private:
  std::uint8_t* out_;
  std::size_t at_ = 0;
};

class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> in) : in_(in) {}
  bool Magic(const std::array<std::uint8_t, 4>& b) {
    const bool ok = std::memcmp(in_.data() + at_, b.data(), 4) == 0;
    at_ += 4;
    return ok;
  }
  template <typename U>
  U Unsigned() {
    U v = 0;
    for (std::size_t i = 0; i < sizeof(U); ++i) v |= static_cast<U>(static_cast<U>(in_[at_++]) << (8 * i));
    return v;
  }
  double Double() { return std::bit_cast<double>(Unsigned<std::uint64_t>()); }

 private:
  std::span<const std::uint8_t> in_;
  std::size_t at_ = 0;
};

// The CRC field (the last four bytes) against the CRC of the bytes before it.
bool CrcMatches(std::span<const std::uint8_t> d) {
  Reader crc(d.subspan(d.size() - 4));
  return crc.Unsigned<std::uint32_t>() == Crc32(d.first(d.size() - 4));
}

}  // namespace

std::uint32_t Crc32(std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(bytes.size())));
}

std::array<std::uint8_t, kStateSize> Encode(const State& s) {
  std::array<std::uint8_t, kStateSize> out{};
  Writer w(out.data());
  w.Bytes(kStateMagic);
  w.Unsigned<std::uint16_t>(kVersion);
  w.Unsigned<std::uint16_t>(s.flags);
  w.Unsigned<std::uint32_t>(s.seq);
  w.Unsigned<std::uint32_t>(s.last_command_seq);
  w.Unsigned<std::uint64_t>(s.t_ns);
  for (double v : s.q) w.Double(v);
  for (double v : s.tilt_E) w.Double(v);
  for (double v : s.tau_applied) w.Double(v);
  w.Crc();
  return out;
}

std::array<std::uint8_t, kCommandSize> Encode(const Command& c) {
  std::array<std::uint8_t, kCommandSize> out{};
  Writer w(out.data());
  w.Bytes(kCommandMagic);
  w.Unsigned<std::uint16_t>(kVersion);
  w.Unsigned<std::uint16_t>(c.flags);
  w.Unsigned<std::uint32_t>(c.seq);
  w.Unsigned<std::uint32_t>(c.timeout_us);
  for (double v : c.tau) w.Double(v);
  w.Unsigned<std::uint32_t>(0);  // reserved
  w.Crc();
  return out;
}

Reject DecodeState(std::span<const std::uint8_t> d, State* out) {
  if (d.size() != kStateSize) return Reject::kSize;
  Reader r(d);
  if (!r.Magic(kStateMagic)) return Reject::kMagic;
  if (r.Unsigned<std::uint16_t>() != kVersion) return Reject::kVersion;
  if (!CrcMatches(d)) return Reject::kCrc;
  State s;
  s.flags = r.Unsigned<std::uint16_t>();
  if ((s.flags & ~kStateFlagsKnown) != 0) return Reject::kReservedOrFlags;
  s.seq = r.Unsigned<std::uint32_t>();
  s.last_command_seq = r.Unsigned<std::uint32_t>();
  s.t_ns = r.Unsigned<std::uint64_t>();
  for (double& v : s.q) v = r.Double();
  for (double& v : s.tilt_E) v = r.Double();
  for (double& v : s.tau_applied) v = r.Double();
  for (const auto* a : {&s.q, &s.tilt_E, &s.tau_applied}) {
    for (double v : *a) {
      if (!std::isfinite(v)) return Reject::kNonFinite;
    }
  }
  *out = s;
  return Reject::kNone;
}

Reject DecodeCommand(std::span<const std::uint8_t> d, Command* out) {
  if (d.size() != kCommandSize) return Reject::kSize;
  Reader r(d);
  if (!r.Magic(kCommandMagic)) return Reject::kMagic;
  if (r.Unsigned<std::uint16_t>() != kVersion) return Reject::kVersion;
  if (!CrcMatches(d)) return Reject::kCrc;
  Command c;
  c.flags = r.Unsigned<std::uint16_t>();
  c.seq = r.Unsigned<std::uint32_t>();
  c.timeout_us = r.Unsigned<std::uint32_t>();
  for (double& v : c.tau) v = r.Double();
  const std::uint32_t reserved = r.Unsigned<std::uint32_t>();
  if (reserved != 0 || (c.flags & ~kCommandFlagsKnown) != 0) return Reject::kReservedOrFlags;
  *out = c;
  return Reject::kNone;
}

Reject CheckCommandValues(const Command& c, std::uint32_t min_timeout_us) {
  if (!std::isfinite(c.tau[0]) || !std::isfinite(c.tau[1])) return Reject::kNonFinite;
  if (c.timeout_us < min_timeout_us || c.timeout_us > kMaxTimeoutUs) return Reject::kTimeoutRange;
  if ((c.flags & kEnable) != 0 && (c.flags & kRearm) != 0) return Reject::kRearmWithEnable;
  return Reject::kNone;
}

long RejectCounts::total() const {
  long n = 0;
  for (std::size_t i = 1; i < by_cause.size(); ++i) n += by_cause[i];
  return n;
}

}  // namespace scara::link
