// The fault file (params/faults.h) and the fault injector (hw/link_faults.h): strict loading with named
// errors; loss rates, bursts and sensor faults doing what the file says; the same seed, the same faults.
#include <regex>

#include <gtest/gtest.h>

#include "scara/common/error.h"
#include "scara/hw/link_faults.h"
#include "scara/params/faults.h"

namespace scara {
namespace {

constexpr double kT = 0.002;

void ExpectRejected(const std::string& text, const std::string& pattern) {
  try {
    ParseFaultFile(text, "bad.yaml");
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const Error& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(pattern))) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.yaml", 0), 0u) << e.what();
  }
}

TEST(FaultFile, LoadsEveryKindOfFault) {
  const FaultParams f = ParseFaultFile(R"(
seed: 3
link:
  to_robot: {loss: 0.05, duplicate: 0.01, corrupt: 0.02, delay: 0.0005, jitter: 0.001, reorder: 0.03}
  to_controller: {loss: 0.1}
  bursts:
    - {at: 2.0, samples: 8, direction: both}
    - {at: 4.0, samples: 20, direction: to_robot}
sensors:
  - {at: 1.0, duration: 0.002, kind: spike, channel: alpha, value: 0.1}
  - {at: 2.0, duration: 0.5, kind: stuck, channel: beta}
  - {at: 3.0, duration: 0.1, kind: dropout, channel: q1}
  - {at: 4.0, duration: 0.002, kind: out_of_range, channel: q2, value: 1.0e6}
)",
                                       "faults.yaml");
  EXPECT_EQ(f.seed, 3u);
  EXPECT_DOUBLE_EQ(f.to_robot.jitter, 0.001);
  EXPECT_DOUBLE_EQ(f.to_controller.loss, 0.1);
  EXPECT_DOUBLE_EQ(f.to_controller.duplicate, 0.0);
  ASSERT_EQ(f.bursts.size(), 2u);
  EXPECT_FALSE(f.bursts[1].to_controller);
  ASSERT_EQ(f.sensors.size(), 4u);
  EXPECT_EQ(f.sensors[1].kind, SensorFault::Kind::kStuck);
  EXPECT_EQ(f.sensors[3].channel, SensorFault::Channel::kQ2);
}

TEST(FaultFile, RejectsWhatItDoesNotUnderstand) {
  ExpectRejected("link: {}\n", "missing key 'seed'");
  ExpectRejected("seed: 1\nlink: {to_robot: {loss: 1.5}}\n",
                 "link\\.to_robot\\.loss.*probability in \\[0, 1\\]");
  ExpectRejected("seed: 1\nlink: {to_robot: {los: 0.1}}\n", "unknown key 'link\\.to_robot\\.los'");
  ExpectRejected("seed: 1\nlink: {bursts: [{at: 1, samples: 0, direction: both}]}\n",
                 "samples.*\\[1, 100000\\]");
  ExpectRejected("seed: 1\nlink: {bursts: [{at: 1, samples: 3, direction: up}]}\n",
                 "'both', 'to_robot' or 'to_controller'");
  ExpectRejected("seed: 1\nsensors: [{at: 1, duration: 0.1, kind: wobble, channel: alpha}]\n",
                 "expected 'spike'");
  ExpectRejected("seed: 1\nsensors: [{at: 1, duration: 0.1, kind: stuck, channel: gamma}]\n",
                 "expected 'q1'");
  ExpectRejected("seed: 1\nsensors: [{at: 1, duration: 0.1, kind: stuck, channel: beta, value: 2}]\n",
                 "a stuck fault takes no value");
  ExpectRejected("seed: 1\nsensors: [{at: 1, duration: 0.1, kind: spike, channel: beta}]\n",
                 "missing key.*value");
  ExpectRejected("seed: 1\nsensors: [{at: 1, duration: 0, kind: dropout, channel: beta}]\n", "must be > 0 s");
  ExpectRejected("seed: -1\n", "seed.*>= 0");
}

TEST(LinkFaults, LossRateAndDeterminism) {
  FaultParams f;
  f.seed = 5;
  f.to_robot.loss = 0.05;
  f.to_controller.duplicate = 0.1;
  LinkFaults a(f, kT), b(f, kT);
  long lost = 0, dup = 0;
  for (int i = 0; i < 100'000; ++i) {
    const LinkFaults::Fate fa = a.Decide(LinkFaults::Direction::kToRobot, i * kT, 40);
    const LinkFaults::Fate fb = b.Decide(LinkFaults::Direction::kToRobot, i * kT, 40);
    ASSERT_EQ(fa.lost, fb.lost);
    lost += fa.lost;
    dup += a.Decide(LinkFaults::Direction::kToController, i * kT, 76).copies == 2;
    b.Decide(LinkFaults::Direction::kToController, i * kT, 76);
  }
  EXPECT_NEAR(lost / 1e5, 0.05, 0.004);  // 5.6 sigma of a binomial at n = 1e5
  EXPECT_NEAR(dup / 1e5, 0.1, 0.005);
  EXPECT_EQ(a.counts(LinkFaults::Direction::kToRobot).lost, lost);
}

TEST(LinkFaults, ABurstLosesExactlyItsSamplesInItsDirections) {
  FaultParams f;
  f.bursts.push_back(LossBurst{1.0, 8, true, false});
  LinkFaults faults(f, kT);
  int lost_commands = 0, lost_states = 0;
  for (int k = 0; k < 1000; ++k) {
    lost_states += faults.Decide(LinkFaults::Direction::kToController, k * kT, 76).lost;
    lost_commands += faults.Decide(LinkFaults::Direction::kToRobot, k * kT + 0.0003, 40).lost;
  }
  EXPECT_EQ(lost_commands, 8);
  EXPECT_EQ(lost_states, 0);
}

TEST(LinkFaults, CorruptionFlipsOneBitAndReorderDelaysBySamplePeriod) {
  FaultParams f;
  f.to_controller.corrupt = 1.0;
  f.to_robot.reorder = 1.0;
  f.to_robot.delay = 0.001;
  LinkFaults faults(f, kT);
  for (int i = 0; i < 100; ++i) {
    const LinkFaults::Fate c = faults.Decide(LinkFaults::Direction::kToController, i * kT, 76);
    ASSERT_TRUE(c.corrupt);
    ASSERT_LT(c.corrupt_at, 76u);
    ASSERT_EQ(__builtin_popcount(c.corrupt_mask), 1);
    const LinkFaults::Fate r = faults.Decide(LinkFaults::Direction::kToRobot, i * kT, 40);
    ASSERT_DOUBLE_EQ(r.delay, 0.001 + kT);
  }
}

TEST(LinkFaults, SensorFaultsActOnlyInTheirWindow) {
  FaultParams f;
  f.sensors.push_back({SensorFault::Kind::kSpike, SensorFault::Channel::kAlpha, 0.010, 0.002, 0.1});
  f.sensors.push_back({SensorFault::Kind::kStuck, SensorFault::Channel::kBeta, 0.020, 0.006, 0.0});
  f.sensors.push_back({SensorFault::Kind::kDropout, SensorFault::Channel::kQ1, 0.030, 0.002, 0.0});
  f.sensors.push_back({SensorFault::Kind::kOutOfRange, SensorFault::Channel::kQ2, 0.040, 0.002, 1e6});
  LinkFaults faults(f, kT);
  for (int k = 0; k < 30; ++k) {
    const double t = k * kT;
    std::array<double, 2> q{1.0 + t, 2.0 + t}, tilt{0.001 * k, -0.001 * k};
    faults.ApplySensors(t, q, tilt);
    SCOPED_TRACE(k);
    EXPECT_DOUBLE_EQ(tilt[0], 0.001 * k + (k == 5 ? 0.1 : 0.0));
    EXPECT_DOUBLE_EQ(tilt[1], k >= 10 && k < 13 ? -0.009 : -0.001 * k);  // held at the sample before
    EXPECT_DOUBLE_EQ(q[0], k == 15 ? 0.0 : 1.0 + t);
    EXPECT_DOUBLE_EQ(q[1], k == 20 ? 1e6 : 2.0 + t);
  }
  EXPECT_EQ(faults.faulted_sensor_samples(), 6);
}

}  // namespace
}  // namespace scara
