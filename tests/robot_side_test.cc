// The robot's side of the link (hw/robot_side.h) on a simulated clock: the rules of docs/robot-protocol.md
// "What the robot does with a command" one by one — the watchdogs (20 missed samples, the command's timeout),
// one peer at a time, sequence checks, re-arm, the held pendulum, clamping — and a fuzz of mutated commands
// (CRC recomputed, so that they reach the field checks) in which no rejected datagram may change the torque.
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "link_bytes.h"

#include "scara/hw/robot_side.h"

namespace scara::link {
namespace {

constexpr std::int64_t kPeriodNs = 2'000'000;

RobotSideConfig Config() {
  RobotSideConfig c;
  c.sample_period = 0.002;
  c.torque_limit = Eigen::Vector2d(40.0, 20.0);
  return c;
}

UdpAddress Address(const char* text) { return ParseUdpAddress(text, "test"); }

std::array<std::uint8_t, kCommandSize> Cmd(std::uint16_t flags, std::uint32_t seq, double tau1 = 1.0,
                                           double tau2 = -1.0, std::uint32_t timeout_us = 20'000) {
  Command c;
  c.flags = flags;
  c.seq = seq;
  c.timeout_us = timeout_us;
  c.tau = {tau1, tau2};
  return Encode(c);
}

// A robot with `peer` as its peer, enabled and answered up to sample `samples` (state seq = samples).
struct Running {
  RobotSide side{Config()};
  UdpAddress peer = Address("127.0.0.1:40000");
  std::int64_t now = 0;
  std::uint32_t seq = 0;
  explicit Running(int samples = 3) {
    EXPECT_EQ(side.OnDatagram(Cmd(0, 0), peer, now, true), Reject::kNone);
    for (int k = 0; k < samples; ++k) Step(true);
  }
  // Ends a sample, and answers it when `answer`.
  State Step(bool answer) {
    now += kPeriodNs;
    const State s = side.EndSample(now);
    seq = s.seq;
    if (answer) {
      EXPECT_EQ(side.OnDatagram(Cmd(kEnable, seq), peer, now + 100'000, true), Reject::kNone);
    }
    return s;
  }
};

TEST(RobotSide, HoldsThePendulumAndKeepsTheDrivesOffUntilTheFirstEnable) {
  RobotSide side(Config());
  const UdpAddress peer = Address("127.0.0.1:40000");
  ASSERT_EQ(side.OnDatagram(Cmd(0, 0), peer, 0, true), Reject::kNone);
  State s = side.EndSample(kPeriodNs);
  EXPECT_EQ(s.seq, 1u);
  EXPECT_EQ(s.flags, kPendulumHeld);
  EXPECT_EQ(side.torque(), Eigen::Vector2d::Zero());
  ASSERT_EQ(side.OnDatagram(Cmd(kEnable, 1, 3.0, -2.0), peer, kPeriodNs + 1000, true), Reject::kNone);
  EXPECT_FALSE(side.pendulum_held());
  EXPECT_EQ(side.torque(), Eigen::Vector2d(3.0, -2.0));
  s = side.EndSample(2 * kPeriodNs);
  EXPECT_EQ(s.flags, kTorqueEnabled);
  EXPECT_EQ(s.last_command_seq, 1u);
  EXPECT_EQ(s.tau_applied[0], 3.0);
}

TEST(RobotSide, ClampsTorquesToItsLimits) {
  Running r;
  ASSERT_EQ(r.side.OnDatagram(Cmd(kEnable, r.seq + 0, 0, 0), r.peer, r.now + 1, true), Reject::kOldSeq);
  r.Step(false);
  ASSERT_EQ(r.side.OnDatagram(Cmd(kEnable, r.seq, 100.0, -100.0), r.peer, r.now + 1, true), Reject::kNone);
  EXPECT_EQ(r.side.torque(), Eigen::Vector2d(40.0, -20.0));
}

TEST(RobotSide, TheEarlierWatchdogStopsASilentController) {
  Running r;
  ASSERT_TRUE(r.side.drives_on());
  int samples = 0;
  while (!r.side.safe_torque_off() && samples < 100) {
    const State s = r.Step(false);
    ++samples;
    if (r.side.safe_torque_off()) {
      EXPECT_EQ(s.flags & (kSafeTorqueOff | kTorqueEnabled), kSafeTorqueOff);
    }
  }
  // The last command came 0.1 ms into a sample with a 20 ms timeout: the sample ending 22 ms later (the 11th)
  // is the first past it, before the 20 missed samples are up.
  EXPECT_EQ(samples, 11);
  EXPECT_EQ(r.side.stop_cause(), StopCause::kTimeout);
  EXPECT_EQ(r.side.torque(), Eigen::Vector2d::Zero());
}

TEST(RobotSide, MissedSampleWatchdogFiresAtTwentyWhenTheTimeoutIsLonger) {
  RobotSide side(Config());
  const UdpAddress peer = Address("127.0.0.1:40000");
  std::int64_t now = 0;
  ASSERT_EQ(side.OnDatagram(Cmd(0, 0), peer, now, true), Reject::kNone);
  now += kPeriodNs;
  const State s = side.EndSample(now);
  ASSERT_EQ(side.OnDatagram(Cmd(kEnable, s.seq, 1, 1, 1'000'000), peer, now + 1000, true), Reject::kNone);
  int missed = 0;
  while (!side.safe_torque_off()) {
    now += kPeriodNs;
    side.EndSample(now);
    ++missed;
    ASSERT_LE(missed, 21);
  }
  // The sample in which the command arrived counts as answered; 20 more without one latch the stop.
  EXPECT_EQ(missed, 21);
  EXPECT_EQ(side.stop_cause(), StopCause::kMissedSamples);
  EXPECT_EQ(side.trips(StopCause::kMissedSamples), 1);
}

TEST(RobotSide, TimeoutStopsTheDrivesAtTheCommandsDeadline) {
  Running r;
  const std::int64_t last = r.now + 100'000;  // the last answer's arrival (Running::Step)
  r.side.OnDatagram(Cmd(kEnable, r.seq + 1, 1, 1, 5'000), r.peer, last + 10, true);  // future seq: rejected
  EXPECT_EQ(r.side.rejects()[Reject::kStale], 1);
  r.Step(false);
  ASSERT_EQ(r.side.OnDatagram(Cmd(kEnable, r.seq, 1, 1, 5'000), r.peer, r.now + 10, true), Reject::kNone);
  EXPECT_EQ(r.side.TimeoutDeadlineNs(), r.now + 10 + 5'000'000);
  r.side.CheckTimeout(r.now + 10 + 5'000'000);
  EXPECT_TRUE(r.side.drives_on());
  r.side.CheckTimeout(r.now + 10 + 5'000'001);
  EXPECT_EQ(r.side.stop_cause(), StopCause::kTimeout);
  EXPECT_EQ(r.side.TimeoutDeadlineNs(), std::numeric_limits<std::int64_t>::max());
}

TEST(RobotSide, NoWatchdogWhileTheDrivesAreOff) {
  RobotSide side(Config());
  const UdpAddress peer = Address("127.0.0.1:40000");
  ASSERT_EQ(side.OnDatagram(Cmd(0, 0), peer, 0, true), Reject::kNone);
  for (int k = 1; k <= 100; ++k) side.EndSample(k * kPeriodNs);
  EXPECT_FALSE(side.safe_torque_off());
}

TEST(RobotSide, RejectsOldStaleAndFutureEnableCommandsButAcceptsAnyDisable) {
  Running r;  // answered state 3
  EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable, 3), r.peer, r.now + 2, true), Reject::kOldSeq);  // duplicate
  EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable, 2), r.peer, r.now + 3, true), Reject::kOldSeq);  // older
  EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable, 4), r.peer, r.now + 4, true), Reject::kStale);   // not sent yet
  for (int k = 0; k < 4; ++k) r.Step(false);  // states 4 to 7 sent, none answered
  EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable, 4), r.peer, r.now + 5, true), Reject::kStale);  // 7 - 4 > 2
  EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable, 5), r.peer, r.now + 6, true), Reject::kNone);   // 7 - 5 = 2
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 0), r.peer, r.now + 7, true), Reject::kNone);         // disable, any seq
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 1), r.peer, r.now + 8, true), Reject::kNone);
  EXPECT_FALSE(r.side.drives_on());
  EXPECT_EQ(r.side.rejects()[Reject::kOldSeq], 2);
  EXPECT_EQ(r.side.rejects()[Reject::kStale], 2);
}

TEST(RobotSide, IgnoresASecondControllerWhileItsPeerIsActive) {
  Running r;
  const UdpAddress intruder = Address("127.0.0.1:40001");
  const Eigen::Vector2d before = r.side.torque();
  for (int k = 0; k < 700; ++k) {  // 1.4 s: the peer keeps answering, the intruder keeps trying
    const State s = r.Step(true);
    EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable, s.seq, 30.0, 15.0), intruder, r.now + 200'000, true),
              Reject::kForeign);
    EXPECT_EQ(r.side.torque(), before);
  }
  EXPECT_EQ(r.side.rejects()[Reject::kForeign], 700);
  EXPECT_TRUE(r.peer == r.side.peer());
  // Not even a torque-off or a re-arm from another source while the peer drives the robot.
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 0), intruder, r.now + 300'000, true), Reject::kForeign);
}

TEST(RobotSide, AcceptsANewPeerOnlyWithTheDrivesOffAndTheOldPeerSilentForOneSecond) {
  Running r;
  const UdpAddress next = Address("127.0.0.1:40001");
  ASSERT_EQ(r.side.OnDatagram(Cmd(0, 0), r.peer, r.now + 1, true), Reject::kNone);  // the old peer stops
  const std::int64_t last = r.now + 1;
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 0), next, last + 999'000'000, true), Reject::kForeign);
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 0), next, last + 1'000'000'001, true), Reject::kNone);
  EXPECT_TRUE(next == r.side.peer());
  EXPECT_EQ(r.side.peer_changes(), 1);
  // Now the old one is the foreign source.
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 0), r.peer, last + 1'000'000'002, true), Reject::kForeign);
}

TEST(RobotSide, ANewSourceCannotTakeOverWhileTheDrivesAreOnEvenAfterOneSecond) {
  Running r;
  // The peer's last enable command carried a 1 s timeout and no sample has ended since: the drives are on.
  r.Step(false);
  ASSERT_EQ(r.side.OnDatagram(Cmd(kEnable, r.seq, 1, 1, 1'000'000), r.peer, r.now + 1, true), Reject::kNone);
  const UdpAddress next = Address("127.0.0.1:40001");
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 0), next, r.now + 1'100'000'000, true), Reject::kForeign);
  EXPECT_TRUE(r.side.drives_on());
  EXPECT_TRUE(r.peer == r.side.peer());
}

TEST(RobotSide, SilentPeerWithDrivesOnKeepsTheRobotUntilSafeTorqueOff) {
  Running r;
  const UdpAddress next = Address("127.0.0.1:40001");
  // 2 s of silence with the drives on: the watchdog latches the stop, and only then may another take over.
  for (int k = 0; k < 9; ++k) r.Step(false);
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 0), next, r.now + 1, true), Reject::kForeign);
  for (int k = 0; k < 600; ++k) r.Step(false);
  ASSERT_TRUE(r.side.safe_torque_off());
  EXPECT_EQ(r.side.OnDatagram(Cmd(0, 0), next, r.now + 1, true), Reject::kNone);
}

TEST(RobotSide, RearmClearsTheStopOnlyWithinTheJointLimitsAndNeverWithEnable) {
  Running r;
  r.side.LatchLimit();
  State s = r.Step(false);
  EXPECT_EQ(s.flags, kSafeTorqueOff | kLimitHit);
  EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable | kRearm, s.seq), r.peer, r.now + 1, true),
            Reject::kRearmWithEnable);
  EXPECT_EQ(r.side.OnDatagram(Cmd(kRearm, s.seq), r.peer, r.now + 2, /*joints_within_limits=*/false),
            Reject::kNone);
  EXPECT_TRUE(r.side.safe_torque_off());
  EXPECT_EQ(r.side.rearms_refused(), 1);
  EXPECT_EQ(r.side.OnDatagram(Cmd(kRearm, s.seq), r.peer, r.now + 3, true), Reject::kNone);
  EXPECT_FALSE(r.side.safe_torque_off());
  EXPECT_FALSE(r.side.drives_on());  // re-armed, drives still off until an enable
  s = r.Step(false);
  EXPECT_EQ(s.flags, 0);
  EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable, s.seq), r.peer, r.now + 1, true), Reject::kNone);
  EXPECT_TRUE(r.side.drives_on());
  // An enable while stopped is accepted as a command but moves nothing.
  r.side.LatchLimit();
  s = r.Step(false);
  EXPECT_EQ(r.side.OnDatagram(Cmd(kEnable, s.seq, 5, 5), r.peer, r.now + 1, true), Reject::kNone);
  EXPECT_EQ(r.side.torque(), Eigen::Vector2d::Zero());
  EXPECT_EQ(r.side.trips(StopCause::kLimit), 2);
}

using scara::testing::FixCrc;

TEST(RobotSide, CountsEveryMalformedKindAndAppliesNone) {
  Running r;
  r.Step(false);
  const Eigen::Vector2d before = r.side.torque();
  const auto good = Cmd(kEnable, r.seq, 7.0, 7.0);
  auto expect = [&](std::span<const std::uint8_t> d, Reject why) {
    EXPECT_EQ(r.side.OnDatagram(d, r.peer, r.now + 1, true), why) << ToString(why);
    EXPECT_EQ(r.side.torque(), before);
  };
  expect({good.data(), good.size() - 1}, Reject::kSize);
  std::vector<std::uint8_t> longer(good.begin(), good.end());
  longer.push_back(0);
  expect(longer, Reject::kSize);
  auto d = good;
  d[0] = 'X';
  FixCrc(d);
  expect(d, Reject::kMagic);
  d = good;
  d[4] = 2;
  FixCrc(d);
  expect(d, Reject::kVersion);
  d = good;
  d[20] ^= 1;
  expect(d, Reject::kCrc);
  d = good;
  d[32] = 1;
  FixCrc(d);
  expect(d, Reject::kReservedOrFlags);
  d = good;
  d[6] |= 0x80;
  FixCrc(d);
  expect(d, Reject::kReservedOrFlags);
  expect(Cmd(kEnable, r.seq, std::numeric_limits<double>::quiet_NaN(), 0), Reject::kNonFinite);
  expect(Cmd(kEnable, r.seq, std::numeric_limits<double>::infinity(), 0), Reject::kNonFinite);
  expect(Cmd(kEnable, r.seq, 1, 1, 1999), Reject::kTimeoutRange);
  expect(Cmd(kEnable, r.seq, 1, 1, kMaxTimeoutUs + 1), Reject::kTimeoutRange);
  EXPECT_EQ(r.side.rejects().total(), 11);
  EXPECT_EQ(r.side.OnDatagram(good, r.peer, r.now + 2, true), Reject::kNone);
  EXPECT_EQ(r.side.torque(), Eigen::Vector2d(7.0, 7.0));
}

TEST(RobotSide, FuzzedCommandsNeverMoveTheRobotUnlessAccepted) {
  Running r;
  std::mt19937_64 rng(13);
  std::uniform_int_distribution<int> byte(0, 255), pick(0, 9);
  long accepted = 0;
  for (int i = 0; i < 100'000; ++i) {
    if (i % 50 == 0) r.Step(false);
    std::array<std::uint8_t, kCommandSize> d =
        Cmd(kEnable, r.seq - static_cast<std::uint32_t>(i % 4),
            std::uniform_real_distribution<double>(-100, 100)(rng), 0.5);
    const int kind = pick(rng);
    std::vector<std::uint8_t> datagram;
    if (kind == 0) {  // random bytes of a random length
      datagram.resize(static_cast<std::size_t>(byte(rng)) % 80);
      for (auto& b : datagram) b = static_cast<std::uint8_t>(byte(rng));
    } else {  // 1-4 mutated bytes of a well-formed command, the CRC recomputed in most
      for (int m = 0, n = 1 + pick(rng) % 4; m < n; ++m)
        d[static_cast<std::size_t>(byte(rng)) % 36] = static_cast<std::uint8_t>(byte(rng));
      if (kind > 2) FixCrc(d);
      datagram.assign(d.begin(), d.end());
    }
    const Eigen::Vector2d before = r.side.torque();
    const bool on_before = r.side.drives_on();
    Command decoded;
    const Reject why = r.side.OnDatagram(datagram, r.peer, r.now + 1 + i % 1000, true);
    if (why != Reject::kNone) {
      ASSERT_EQ(r.side.torque(), before);
      ASSERT_EQ(r.side.drives_on(), on_before);
      continue;
    }
    ++accepted;
    ASSERT_EQ(DecodeCommand(datagram, &decoded), Reject::kNone);
    ASSERT_TRUE(std::isfinite(decoded.tau[0]) && std::isfinite(decoded.tau[1]));
    ASSERT_TRUE(r.side.torque().allFinite());
    ASSERT_LE(r.side.torque().cwiseAbs().maxCoeff(), 40.0);
    if ((decoded.flags & kEnable) == 0) {
      ASSERT_EQ(r.side.torque(), Eigen::Vector2d::Zero());
    }
  }
  EXPECT_GT(accepted, 0);
  EXPECT_GT(r.side.rejects()[Reject::kOldSeq] + r.side.rejects()[Reject::kStale], 0);
  EXPECT_GT(r.side.rejects()[Reject::kTimeoutRange], 0);
}

}  // namespace
}  // namespace scara::link
