// The robot link's two UDP packets (docs/robot-protocol.md is the specification; this header is the only
// code that touches their bytes). The robot sends a State every sample; the controller answers it with a
// Command. All fields little-endian, packed, no padding; the last four bytes of each packet are the CRC-32
// (IEEE 802.3, zlib's) of every byte before them.
//
//   State   (robot -> controller), 76 bytes:
//     0 "SCRS" | 4 u16 version | 6 u16 flags | 8 u32 seq | 12 u32 last_command_seq | 16 u64 t_ns |
//     24 f64 q1 | 32 f64 q2 | 40 f64 tilt_alpha_E | 48 f64 tilt_beta_E | 56 f64 tau_applied1 |
//     64 f64 tau_applied2 | 72 u32 crc32
//   Command (controller -> robot), 40 bytes:
//     0 "SCRC" | 4 u16 version | 6 u16 flags | 8 u32 seq | 12 u32 timeout_us | 16 f64 tau1 | 24 f64 tau2 |
//     32 u32 reserved = 0 | 36 u32 crc32
//
// Decoding checks what the bytes alone can tell, in the specification's order, and names the first rule a
// datagram breaks; the checks that need the receiver's state (the peer, the sequence numbers) are the
// receiver's.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "scara/common/enum_names.h"

namespace scara::link {

inline constexpr std::uint16_t kVersion = 1;
inline constexpr std::size_t kStateSize = 76;
inline constexpr std::size_t kCommandSize = 40;
inline constexpr std::uint32_t kMaxTimeoutUs = 1'000'000;

// State flags.
inline constexpr std::uint16_t kTorqueEnabled = 1 << 0;
inline constexpr std::uint16_t kSafeTorqueOff = 1 << 1;  // latched by a watchdog or a limit
inline constexpr std::uint16_t kPendulumHeld = 1 << 2;   // held at its initial tilt until the first enable
inline constexpr std::uint16_t kLimitHit = 1 << 3;       // a joint or velocity limit latched the stop
inline constexpr std::uint16_t kStateFlagsKnown = kTorqueEnabled | kSafeTorqueOff | kPendulumHeld | kLimitHit;
// Command flags.
inline constexpr std::uint16_t kEnable = 1 << 0;  // apply these torques (0: zero torque, drives off)
inline constexpr std::uint16_t kRearm = 1 << 1;   // clear a latched safe torque off (only with enable = 0)
inline constexpr std::uint16_t kCommandFlagsKnown = kEnable | kRearm;

struct State {
  std::uint16_t flags = 0;
  std::uint32_t seq = 0;               // the robot's sample count, 1 for the first state sent
  std::uint32_t last_command_seq = 0;  // seq of the command applied in this sample (0: none yet)
  std::uint64_t t_ns = 0;              // ns, the robot's clock
  std::array<double, 2> q{};           // rad, joint side, from the motor encoders (quantised)
  std::array<double, 2> tilt_E{};      // rad, (alpha_E, beta_E) as the Hall sensors deliver them
  std::array<double, 2> tau_applied{};  // N m, joint side, after the robot's clamping (0 in safe torque off)
};

struct Command {
  std::uint16_t flags = 0;
  std::uint32_t seq = 0;         // seq of the state answered (0 before any state, with enable = 0)
  std::uint32_t timeout_us = 0;  // how long the robot may wait for the next command before it stops
  std::array<double, 2> tau{};   // N m, joint side
};

// Why a datagram was rejected, in the order the checks run. kNone: accepted.
enum class Reject {
  kNone,
  kSize,            // not exactly the packet's size
  kMagic,           // not "SCRS" / "SCRC"
  kVersion,         // not kVersion
  kCrc,             // the CRC does not match the bytes before it
  kReservedOrFlags,  // reserved field not 0, or an unknown flag bit set
  kForeign,         // (receiver's check) not from the peer
  kNonFinite,       // a non-finite number (command: torque; state: any value)
  kTimeoutRange,    // command: timeout_us outside [one sample period, kMaxTimeoutUs]
  kRearmWithEnable,  // command: re-arm together with enable = 1
  kOldSeq,          // (receiver's check) not newer than the last accepted one
  kStale,           // (receiver's check) a command answering a state more than 2 samples old
};
}  // namespace scara::link

namespace scara {
template <>
struct EnumNames<link::Reject> {
  static constexpr std::array<std::pair<link::Reject, const char*>, 12> kNames{
      {{link::Reject::kNone, "none"},
       {link::Reject::kSize, "size"},
       {link::Reject::kMagic, "magic"},
       {link::Reject::kVersion, "version"},
       {link::Reject::kCrc, "crc"},
       {link::Reject::kReservedOrFlags, "reserved_or_flags"},
       {link::Reject::kForeign, "foreign"},
       {link::Reject::kNonFinite, "non_finite"},
       {link::Reject::kTimeoutRange, "timeout_range"},
       {link::Reject::kRearmWithEnable, "rearm_with_enable"},
       {link::Reject::kOldSeq, "old_seq"},
       {link::Reject::kStale, "stale"}}};
};
}  // namespace scara

namespace scara::link {

inline constexpr std::size_t kRejectKinds = EnumNames<Reject>::kNames.size();

// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF), as zlib.crc32.
std::uint32_t Crc32(std::span<const std::uint8_t> bytes);

std::array<std::uint8_t, kStateSize> Encode(const State& s);
std::array<std::uint8_t, kCommandSize> Encode(const Command& c);

// The structural checks (size, magic, version, CRC, unknown flag bits) and, for a state, finite values;
// *out is written only when the datagram passes them.
Reject DecodeState(std::span<const std::uint8_t> datagram, State* out);
// The command's structural checks (size, magic, version, CRC, reserved field and unknown flag bits).
Reject DecodeCommand(std::span<const std::uint8_t> datagram, Command* out);
// The command's value checks, after the receiver's peer check: finite torques, timeout_us in
// [min_timeout_us, kMaxTimeoutUs] (min: one sample period), no re-arm together with enable.
Reject CheckCommandValues(const Command& c, std::uint32_t min_timeout_us);

// Rejected datagrams by cause: a receiver's counters.
struct RejectCounts {
  std::array<long, kRejectKinds> by_cause{};
  void Count(Reject r) { ++by_cause[static_cast<std::size_t>(r)]; }
  long operator[](Reject r) const { return by_cause[static_cast<std::size_t>(r)]; }
  long total() const;  // every cause but kNone
};

}  // namespace scara::link
