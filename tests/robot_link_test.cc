// The robot link's packets (hw/robot_link.h, docs/robot-protocol.md) against byte strings written
// independently of this code (Python's struct.pack("<...") and zlib.crc32, as docs/robot-protocol.md shows),
// every rejection kind, and a fuzz of both decoders: random and mutated datagrams, most with the CRC
// recomputed so that they reach the field checks, none may crash or be accepted with values the rules forbid.
#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "link_bytes.h"

#include "scara/hw/robot_link.h"

namespace scara::link {
namespace {

// struct.pack("<4sHHIIQ6d", b"SCRS", 1, 0b0101, 42, 41, 84_000_000, 0.25, 1.5, 0.003, -0.006, 1.25, -0.5)
// followed by struct.pack("<I", zlib.crc32(...)).
const std::vector<std::uint8_t> kState = {
    0x53, 0x43, 0x52, 0x53, 0x01, 0x00, 0x05, 0x00, 0x2a, 0x00, 0x00, 0x00, 0x29, 0x00, 0x00, 0x00,
    0x00, 0xbd, 0x01, 0x05, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0, 0x3f,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf8, 0x3f, 0xfa, 0x7e, 0x6a, 0xbc, 0x74, 0x93, 0x68, 0x3f,
    0xfa, 0x7e, 0x6a, 0xbc, 0x74, 0x93, 0x78, 0xbf, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf4, 0x3f,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0xbf, 0xaa, 0x9b, 0x8c, 0x9e};
// struct.pack("<4sHHII2dI", b"SCRC", 1, 1, 42, 20000, 2.5, -1.0, 0) and its CRC.
const std::vector<std::uint8_t> kCommand = {
    0x53, 0x43, 0x52, 0x43, 0x01, 0x00, 0x01, 0x00, 0x2a, 0x00, 0x00, 0x00, 0x20, 0x4e, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0xbf,
    0x00, 0x00, 0x00, 0x00, 0x47, 0x70, 0x82, 0x03};

State KnownState() {
  State s;
  s.flags = kTorqueEnabled | kPendulumHeld;
  s.seq = 42;
  s.last_command_seq = 41;
  s.t_ns = 84'000'000;
  s.q = {0.25, 1.5};
  s.tilt_E = {0.003, -0.006};
  s.tau_applied = {1.25, -0.5};
  return s;
}

Command KnownCommand() {
  Command c;
  c.flags = kEnable;
  c.seq = 42;
  c.timeout_us = 20000;
  c.tau = {2.5, -1.0};
  return c;
}

using scara::testing::FixCrc;

void PutDouble(std::vector<std::uint8_t>& d, std::size_t at, double v) {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  for (int i = 0; i < 8; ++i) d[at + i] = static_cast<std::uint8_t>(bits >> (8 * i));
}

TEST(RobotLink, Crc32IsZlibs) {
  const std::string check = "123456789";  // the CRC-32 check value of every catalogue
  EXPECT_EQ(Crc32({reinterpret_cast<const std::uint8_t*>(check.data()), check.size()}), 0xCBF43926u);
  EXPECT_EQ(Crc32({}), 0u);
}

TEST(RobotLink, EncodesTheKnownPacketsByteForByte) {
  const auto s = Encode(KnownState());
  EXPECT_EQ(std::vector<std::uint8_t>(s.begin(), s.end()), kState);
  const auto c = Encode(KnownCommand());
  EXPECT_EQ(std::vector<std::uint8_t>(c.begin(), c.end()), kCommand);
  EXPECT_EQ(kState.size(), kStateSize);
  EXPECT_EQ(kCommand.size(), kCommandSize);
}

TEST(RobotLink, DecodesTheKnownPackets) {
  State s;
  ASSERT_EQ(DecodeState(kState, &s), Reject::kNone);
  const State e = KnownState();
  EXPECT_EQ(s.flags, e.flags);
  EXPECT_EQ(s.seq, e.seq);
  EXPECT_EQ(s.last_command_seq, e.last_command_seq);
  EXPECT_EQ(s.t_ns, e.t_ns);
  EXPECT_EQ(s.q, e.q);
  EXPECT_EQ(s.tilt_E, e.tilt_E);
  EXPECT_EQ(s.tau_applied, e.tau_applied);
  Command c;
  ASSERT_EQ(DecodeCommand(kCommand, &c), Reject::kNone);
  EXPECT_EQ(c.flags, kEnable);
  EXPECT_EQ(c.seq, 42u);
  EXPECT_EQ(c.timeout_us, 20000u);
  EXPECT_EQ(c.tau, KnownCommand().tau);
  EXPECT_EQ(CheckCommandValues(c, 2000), Reject::kNone);
}

TEST(RobotLink, EveryMalformedStateIsRejectedByItsCause) {
  State s;
  s.seq = 7;  // must stay untouched by every rejection
  auto expect = [&](std::vector<std::uint8_t> d, Reject why) {
    EXPECT_EQ(DecodeState(d, &s), why) << ToString(why);
    EXPECT_EQ(s.seq, 7u);
  };
  expect({kState.begin(), kState.end() - 1}, Reject::kSize);  // short
  std::vector<std::uint8_t> d = kState;
  d.push_back(0);
  expect(d, Reject::kSize);  // long
  expect({}, Reject::kSize);
  d = kState;
  d[3] = 'C';  // a command's magic
  FixCrc(d);
  expect(d, Reject::kMagic);
  d = kState;
  d[4] = 2;  // version 2
  FixCrc(d);
  expect(d, Reject::kVersion);
  d = kState;
  d[30] ^= 0x01;  // one bit of q1, CRC not fixed
  expect(d, Reject::kCrc);
  d = kState;
  d[7] = 0x80;  // unknown flag bit 15
  FixCrc(d);
  expect(d, Reject::kReservedOrFlags);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    for (std::size_t at : {24u, 40u, 64u}) {  // q1, tilt_alpha_E, tau_applied2
      d = kState;
      PutDouble(d, at, bad);
      FixCrc(d);
      expect(d, Reject::kNonFinite);
    }
  }
}

TEST(RobotLink, EveryMalformedCommandIsRejectedByItsCause) {
  Command c;
  c.seq = 7;
  auto expect = [&](std::vector<std::uint8_t> d, Reject why) {
    EXPECT_EQ(DecodeCommand(d, &c), why) << ToString(why);
    EXPECT_EQ(c.seq, 7u);
  };
  expect({kCommand.begin(), kCommand.begin() + 39}, Reject::kSize);
  expect(std::vector<std::uint8_t>(kState.begin(), kState.end()), Reject::kSize);  // a state sent back
  std::vector<std::uint8_t> d = kCommand;
  d[0] = 'X';
  FixCrc(d);
  expect(d, Reject::kMagic);
  d = kCommand;
  d[5] = 1;  // version 257
  FixCrc(d);
  expect(d, Reject::kVersion);
  d = kCommand;
  d[36] ^= 0xFF;  // the CRC itself
  expect(d, Reject::kCrc);
  d = kCommand;
  d[32] = 1;  // reserved != 0
  FixCrc(d);
  expect(d, Reject::kReservedOrFlags);
  d = kCommand;
  d[6] = 0x04;  // unknown flag bit 2
  FixCrc(d);
  expect(d, Reject::kReservedOrFlags);

  // Value checks: non-finite torque, timeout out of range, re-arm with enable.
  Command v = KnownCommand();
  v.tau[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(CheckCommandValues(v, 2000), Reject::kNonFinite);
  v = KnownCommand();
  v.tau[0] = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckCommandValues(v, 2000), Reject::kNonFinite);
  v = KnownCommand();
  v.timeout_us = 1999;  // below one 2 ms sample
  EXPECT_EQ(CheckCommandValues(v, 2000), Reject::kTimeoutRange);
  v.timeout_us = kMaxTimeoutUs + 1;
  EXPECT_EQ(CheckCommandValues(v, 2000), Reject::kTimeoutRange);
  v.timeout_us = kMaxTimeoutUs;
  EXPECT_EQ(CheckCommandValues(v, 2000), Reject::kNone);
  v.flags = kEnable | kRearm;
  EXPECT_EQ(CheckCommandValues(v, 2000), Reject::kRearmWithEnable);
  v.flags = kRearm;
  EXPECT_EQ(CheckCommandValues(v, 2000), Reject::kNone);
}

TEST(RobotLink, RejectCountsCountByCause) {
  RejectCounts n;
  n.Count(Reject::kCrc);
  n.Count(Reject::kCrc);
  n.Count(Reject::kForeign);
  EXPECT_EQ(n[Reject::kCrc], 2);
  EXPECT_EQ(n[Reject::kForeign], 1);
  EXPECT_EQ(n[Reject::kSize], 0);
  EXPECT_EQ(n.total(), 3);
  EXPECT_STREQ(ToString(Reject::kTimeoutRange), "timeout_range");
}

// 200 000 datagrams: random lengths and bytes, and the known packets with 1-8 random byte changes (in three
// of four packets only behind the magic and the version), two thirds of those with the CRC recomputed. No crash (the sanitizers run this test), and whatever a decoder
// accepts obeys the rules: finite values, known flags, and for a command that passes the value checks a
// finite torque.
TEST(RobotLink, FuzzedDatagramsNeverCrashOrPassInvalidValues) {
  std::mt19937_64 rng(20261218);
  std::uniform_int_distribution<int> byte(0, 255);
  long accepted_states = 0, accepted_commands = 0, reached_fields = 0;
  for (int i = 0; i < 200'000; ++i) {
    std::vector<std::uint8_t> d;
    const int kind = i % 4;
    if (kind == 0) {
      d.resize(std::uniform_int_distribution<int>(0, 100)(rng));
      for (auto& b : d) b = static_cast<std::uint8_t>(byte(rng));
    } else {
      d = (kind == 1 || kind == 3) ? kState : kCommand;
      const int changes = std::uniform_int_distribution<int>(1, 8)(rng);
      const std::size_t first = i % 16 < 12 ? 6 : 0;  // keep the header in most
      for (int k = 0; k < changes; ++k) {
        d[std::uniform_int_distribution<std::size_t>(first, d.size() - 5)(rng)] =
            static_cast<std::uint8_t>(byte(rng));
      }
      if (i % 3 != 0) FixCrc(d);
    }
    State s;
    const Reject rs = DecodeState(d, &s);
    if (rs == Reject::kNone) {
      ++accepted_states;
      for (double v : {s.q[0], s.q[1], s.tilt_E[0], s.tilt_E[1], s.tau_applied[0], s.tau_applied[1]}) {
        ASSERT_TRUE(std::isfinite(v));
      }
      ASSERT_EQ(s.flags & ~kStateFlagsKnown, 0);
    }
    Command c;
    const Reject rc = DecodeCommand(d, &c);
    // Past the CRC: accepted, or rejected by a field check.
    reached_fields += rs == Reject::kNone || rs > Reject::kCrc || rc == Reject::kNone || rc > Reject::kCrc;
    if (rc == Reject::kNone) {
      ASSERT_EQ(c.flags & ~kCommandFlagsKnown, 0);
      if (CheckCommandValues(c, 2000) == Reject::kNone) {
        ++accepted_commands;
        ASSERT_TRUE(std::isfinite(c.tau[0]) && std::isfinite(c.tau[1]));
        ASSERT_GE(c.timeout_us, 2000u);
        ASSERT_LE(c.timeout_us, kMaxTimeoutUs);
      }
    }
  }
  // The mutations reached the field checks, and some mutated packets were still valid (a changed value).
  EXPECT_GT(reached_fields, 50'000);
  EXPECT_GT(accepted_states, 1000);
  EXPECT_GT(accepted_commands, 1000);
}

}  // namespace
}  // namespace scara::link
