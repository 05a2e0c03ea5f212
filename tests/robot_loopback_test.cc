// The robot link over loopback on the wall clock: the robot stand-in (runtime/robot_server.h) in one thread,
// the controller's side (hw/udp_robot.h, runtime/robot_run.h) in another, real UDP sockets between them.
// What is asserted are outcomes a slow machine cannot change: the LQR balances, a second controller is
// ignored, the robot's and the controller's watchdogs stop within their bounds (counted in samples), and
// fuzzed datagrams to either side are rejected and counted without moving the robot. Label realtime.
#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "link_bytes.h"

#include "fake_robot.h"

#include "scara/control/lqr_controller.h"
#include "scara/hw/robot_side.h"
#include "scara/hw/udp_robot.h"
#include "scara/params/scenario.h"
#include "scara/runtime/robot_run.h"
#include "scara/runtime/robot_server.h"

namespace scara {
namespace {

using testing::FakeRobot;
using testing::StateNumber;

RobotFile Robot() { return LoadRobotFile(std::string(SCARA_SOURCE_DIR) + "/config/scara.yaml"); }

// robot-server in a thread on a kernel-chosen loopback port.
class ServerThread {
 public:
  ServerThread(const RobotFile& robot, double duration) {
    RobotServerOptions options;
    options.bind = Loopback(0);
    options.duration = duration;
    options.wait_for_controller = 10;
    options.link.sample_period = robot.control.sample_period;
    options.link.torque_limit = robot.plant.model.arm.torque_limit;
    options.on_listening = [this](const UdpAddress& a) {
      address_ = a;
      listening_.store(true);
    };
    const Scenario scenario = DefaultScenario(robot);
    thread_ = std::thread([this, robot, scenario, options] {
      try {
        result_ = RunRobotServer(robot.plant, scenario, options, stop_);
      } catch (const std::exception& e) {
        error_ = e.what();
      }
      listening_.store(true);
    });
    while (!listening_.load()) std::this_thread::yield();
  }
  ~ServerThread() { Join(); }
  const UdpAddress& address() const { return address_; }
  void Stop() { stop_.store(true); }
  const RobotServerResult& Join() {
    if (thread_.joinable()) thread_.join();
    EXPECT_EQ(error_, "");
    return result_;
  }

 private:
  std::atomic<bool> listening_{false}, stop_{false};
  UdpAddress address_;
  RobotServerResult result_;
  std::string error_;
  std::thread thread_;
};

// The controller's side of the link to `a`. Its watchdog is widened to 50 samples unless a test is about it:
// this virtual machine stalls a thread for 20 ms now and then, and a test about the robot's watchdogs or a
// foreign controller must not end early because of that.
UdpRobotOptions LinkTo(const UdpAddress& a, std::uint32_t timeout_us = 20'000, int watchdog_samples = 50) {
  UdpRobotOptions o;
  o.robot = a;
  o.timeout_us = timeout_us;
  o.watchdog_samples = watchdog_samples;
  return o;
}

TEST(RobotLoopback, LqrBalancesWhileASecondControllerIsIgnored) {
  const RobotFile robot = Robot();
  ServerThread server(robot, 3.5);
  UdpRobot link(LinkTo(server.address(), /*timeout_us=*/100'000));
  // The intruder: valid enable commands (right CRC, plausible seq and torques) from another socket.
  std::atomic<bool> done{false};
  std::thread intruder([&] {
    UdpSocket s;
    for (std::uint32_t k = 1; !done.load(); ++k) {
      link::Command c;
      c.flags = link::kEnable;
      c.seq = k;
      c.timeout_us = 20'000;
      c.tau = {30.0, -15.0};
      s.SendTo(link::Encode(c), server.address());
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  LqrController lqr(robot.model, robot.control.lqr, robot.control.sample_period);
  const FrictionCompensation friction(MakeFrictionCompensationModel(robot.control.friction_compensation));
  RobotRunOptions options;
  options.duration = 3.0;
  const RobotRunResult run = RunOnRobot(robot, link, lqr, friction, options, RealTimeSetup{});
  done.store(true);
  intruder.join();
  server.Stop();
  const RobotServerResult& srv = server.Join();
  EXPECT_EQ(run.summary.stop_reason, StopReason::kDuration) << run.summary.message;
  EXPECT_TRUE(run.summary.balanced);
  EXPECT_LT(run.summary.max_tilt, 0.02);
  EXPECT_GT(srv.summary.rejects[link::Reject::kForeign], 100);
  EXPECT_EQ(srv.summary.first_stop_cause, "");  // the intruder never tripped or moved the robot
  EXPECT_FALSE(srv.summary.fell);
  EXPECT_GE(srv.summary.release_time, 0.0);
  EXPECT_LE(srv.summary.max_abs_torque, robot.plant.model.arm.torque_limit.maxCoeff());
  // Every state read was answered (the count of samples equals the commands that answered them, plus the
  // start-up and the torque-off commands).
  EXPECT_EQ(run.summary.cycle.samples + 1, static_cast<long>(run.log.size()));
}

// Answers `samples` states with a small torque, then falls silent.
void AnswerThenStop(UdpRobot& link, int samples) {
  link.Connect();
  for (int k = 0; k < samples; ++k) {
    link.Read();
    link.Write(Eigen::Vector2d(0.5, 0.2));
  }
}

// The first sample (seq) whose state reports safe torque off.
std::uint32_t FirstStopSeq(const RobotServerResult& r) {
  for (const RobotServerLogRow& row : r.log) {
    if ((row.flags & link::kSafeTorqueOff) != 0) return row.seq;
  }
  return 0;
}

// The LQR's commands, and a record of what the loop handed Start: a start-up that takes 0.1 s, as an NMPC's
// unhurried solve may, and a Reset that takes reset_time.
class StartRecorder final : public Controller {
 public:
  explicit StartRecorder(const RobotFile& robot) : lqr_(robot.model, robot.control.lqr, robot.control.sample_period) {}
  std::string Name() const override { return "start_recorder"; }
  void Reset() override {
    ++resets;
    std::this_thread::sleep_for(reset_time);
  }
  void Start(const StateEstimate& estimate, const Setpoint& setpoint) override {
    ++starts;
    started_after_reset_before_compute = resets == 1 && computes == 0;
    start = estimate;
    start_setpoint = setpoint;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  void SetCommandDelay(double seconds) override { delay = seconds; }
  ControlOutput Compute(const StateEstimate& estimate, const Setpoint& setpoint) override {
    delays.push_back(delay);
    if (computes == 0) {
      first = estimate;
      first_setpoint = setpoint;
    }
    if (computes++ == slow_sample) std::this_thread::sleep_for(std::chrono::milliseconds(3));
    return lqr_.Compute(estimate, setpoint);
  }

  int resets = 0, starts = 0, computes = 0;
  int slow_sample = -1;  // the sample whose Compute takes 3 ms, longer than the period (-1: none)
  std::chrono::milliseconds reset_time{0};
  double delay = -1;           // the last SetCommandDelay (s; -1: never called)
  std::vector<double> delays;  // the command delay in force at each Compute
  bool started_after_reset_before_compute = false;
  StateEstimate start, first;
  Setpoint start_setpoint, first_setpoint;

 private:
  LqrController lqr_;
};

// `controller` on the robot stand-in over loopback for `duration` s (the commands' timeout 100 ms); the
// stand-in runs 2.5 s longer, for the start-up and the braking.
RobotRunResult RunOverLoopback(const RobotFile& robot, Controller& controller, double duration) {
  ServerThread server(robot, duration + 2.5);
  UdpRobot link(LinkTo(server.address(), /*timeout_us=*/100'000));
  const FrictionCompensation friction(MakeFrictionCompensationModel(robot.control.friction_compensation));
  RobotRunOptions options;
  options.duration = duration;
  RobotRunResult run = RunOnRobot(robot, link, controller, friction, options, RealTimeSetup{});
  server.Stop();
  server.Join();
  return run;
}

TEST(RobotLoopback, TheControllerIsResetBeforeStartUpThenStartedFromTheStartUpState) {
  const RobotFile robot = Robot();
  StartRecorder controller(robot);
  controller.reset_time = std::chrono::milliseconds(100);
  const RobotRunResult run = RunOverLoopback(robot, controller, 0.5);
  EXPECT_EQ(run.summary.stop_reason, StopReason::kDuration) << run.summary.message;
  EXPECT_EQ(controller.resets, 1);
  EXPECT_EQ(controller.starts, 1);
  EXPECT_TRUE(controller.started_after_reset_before_compute);
  // The drives were off and the pendulum held: the start-up state is the first sample's (the same encoder
  // angles, the tilts within the Hall sensors' noise, 0.5 mrad), at rest over the scenario's pivot; the set
  // point is where the pivot was, the same for Start and the samples.
  const Scenario scenario = DefaultScenario(robot);
  EXPECT_LT((controller.start.q - scenario.initial.head<2>()).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((controller.start.q - controller.first.q).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((controller.start.theta_W - controller.first.theta_W).cwiseAbs().maxCoeff(), 5e-3);
  EXPECT_EQ(controller.start.dq, Eigen::Vector2d::Zero());
  EXPECT_EQ(controller.start_setpoint.p_pivot_W, controller.first_setpoint.p_pivot_W);
  EXPECT_LT((controller.start_setpoint.p_pivot_W - scenario.setpoint_W).norm(), 1e-3);
  // The 50 states that came during the 0.1 s start-up were dropped, not counted as missed or superseded. The
  // 0.1 s Reset ran before start-up, while the robot sent nothing: after it, 50 more would have come.
  ASSERT_FALSE(run.log.empty());
  EXPECT_GE(run.log.front().seq, 45u);
  EXPECT_LT(run.log.front().seq, 85u);
  EXPECT_LT(run.summary.cycle.states_missed, 40);
}

TEST(RobotLoopback, TheControllerIsToldTheAnswersMeanTimeSinceTheirStateWasDueAsTheCommandDelay) {
  // Before each sample's Compute the command delay in force is the mean, over the (up to 256) answers before
  // it, of their state's lateness plus their latency, each counted at most a period, in steps of 0.1 ms; 0
  // before the first answer.
  const RobotFile robot = Robot();
  const double T = robot.control.sample_period;
  StartRecorder controller(robot);
  controller.slow_sample = 100;  // one answer 3 ms late: counted as a period
  const RobotRunResult run = RunOverLoopback(robot, controller, 0.8);
  ASSERT_EQ(run.summary.stop_reason, StopReason::kDuration) << run.summary.message;
  ASSERT_EQ(controller.delays.size(), static_cast<std::size_t>(controller.computes));
  ASSERT_GT(controller.computes, 260);
  EXPECT_EQ(controller.delays[0], 0.0);
  for (int k : {1, 50, 101, 257, controller.computes - 1}) {
    double sum = 0;
    const int first = std::max(0, k - 256);
    for (int i = first; i < k; ++i) sum += std::min(run.log[i].lateness + run.log[i].latency, T);
    const double expected = std::round(sum / (k - first) / 1e-4) * 1e-4;
    EXPECT_NEAR(controller.delays[k], expected, 1e-12) << "sample " << k;
  }
  // The late answer raised the mean by about a period / 256 while it was in the window.
  EXPECT_GT(run.log[100].latency, T);
}

// The LQR's commands, and the compute budget the loop gave each sample, by the state's seq.
class BudgetRecorder final : public Controller {
 public:
  explicit BudgetRecorder(const RobotFile& robot)
      : lqr_(robot.model, robot.control.lqr, robot.control.sample_period), T_(robot.control.sample_period) {}
  std::string Name() const override { return "budget_recorder"; }
  void SetComputeBudget(double seconds) override { budget_ = seconds; }
  ControlOutput Compute(const StateEstimate& estimate, const Setpoint& setpoint) override {
    budgets.emplace_back(static_cast<std::uint32_t>(std::lround(estimate.t / T_)), budget_);
    return lqr_.Compute(estimate, setpoint);
  }
  std::vector<std::pair<std::uint32_t, double>> budgets;  // (seq, s)

 private:
  LqrController lqr_;
  double T_;
  double budget_ = -1;
};

TEST(RobotLoopback, AStateThatArrivesLateLeavesTheSolveThatMuchLessOfItsPeriod) {
  // A hand-driven robot sends a still arm every 2 ms on its own schedule (robot time seq x 2 ms), the state
  // of seq 100 1 ms late. The loop measures each state's lateness against that schedule and hands the
  // controller the real-time deadline less it (and less the time the state waited for the loop): the late
  // state's answer still goes out before the next state is due.
  const RobotFile robot = Robot();
  const double deadline = robot.control.realtime.mpc_max_solve_time;
  const Scenario scenario = DefaultScenario(robot);
  FakeRobot fake;
  auto still = [&](std::uint32_t seq) {
    link::State s = StateNumber(seq);
    s.q = {scenario.initial[0], scenario.initial[1]};
    s.tilt_E = {0.0, 0.0};
    return s;
  };
  constexpr std::uint32_t kLate = 100, kLast = 200;
  std::thread sender([&] {
    EXPECT_EQ(fake.Receive().flags, 0);  // start-up
    const auto t0 = std::chrono::steady_clock::now();
    for (std::uint32_t seq = 1; seq <= kLast; ++seq) {
      auto due = t0 + std::chrono::microseconds(2000 * (seq - 1));
      if (seq == kLate) due += std::chrono::microseconds(1000);
      std::this_thread::sleep_until(due);
      fake.Send(still(seq));
    }
  });
  UdpRobot link(LinkTo(fake.socket.LocalAddress()));
  BudgetRecorder controller(robot);
  const FrictionCompensation friction(MakeFrictionCompensationModel(robot.control.friction_compensation));
  RobotRunOptions options;
  options.duration = 0.3;  // 150 samples, then the stop (the fake's states end at seq 200)
  const RobotRunResult run = RunOnRobot(robot, link, controller, friction, options, RealTimeSetup{});
  sender.join();
  ASSERT_EQ(run.summary.stop_reason, StopReason::kDuration) << run.summary.message;
  std::vector<double> on_time;
  double late_budget = -1, late_lateness = -1;
  for (const auto& [seq, budget] : controller.budgets) {
    if (seq == kLate)
      late_budget = budget;
    else
      on_time.push_back(budget);
  }
  for (const RobotLogRow& row : run.log) {
    if (row.seq == kLate) late_lateness = row.lateness;
  }
  ASSERT_GE(late_budget, 0.0) << "seq " << kLate << " was not computed";
  EXPECT_GE(late_lateness, 0.9e-3);
  EXPECT_LT(late_budget, deadline - 0.9e-3);
  // The states on schedule keep nearly all of the deadline (a stall of this machine may cut a few).
  ASSERT_GT(on_time.size(), 100u);
  std::nth_element(on_time.begin(), on_time.begin() + on_time.size() / 2, on_time.end());
  EXPECT_GT(on_time[on_time.size() / 2], deadline - 0.3e-3);
  EXPECT_LE(*std::max_element(on_time.begin(), on_time.end()), deadline);
}

TEST(RobotLoopback, AnswersMoreThanAPeriodAfterTheirStateAreCounted) {
  const RobotFile robot = Robot();
  StartRecorder controller(robot);
  controller.slow_sample = 50;
  const RobotRunResult run = RunOverLoopback(robot, controller, 0.3);
  ASSERT_GT(run.log.size(), 51u);
  // The slow sample's answer went out 3 ms after its state; the count is the rows' (a stall of this machine
  // may add its own).
  EXPECT_GT(run.log[50].latency, 3e-3);
  long over = 0;
  for (const RobotLogRow& row : run.log) over += row.latency > robot.control.sample_period;
  EXPECT_GE(run.summary.cycle.answered_over_period, 1);
  EXPECT_EQ(run.summary.cycle.answered_over_period, over);
}

TEST(RobotLoopback, RobotStopsAfterTwentyMissingCommands) {
  const RobotFile robot = Robot();
  ServerThread server(robot, 0.4);
  UdpRobot link(LinkTo(server.address(), /*timeout_us=*/1'000'000));  // only the sample count can fire
  AnswerThenStop(link, 50);
  const RobotServerResult& srv = server.Join();
  ASSERT_EQ(srv.summary.first_stop_cause, "missed_samples");
  // The sample in which the last command arrived, by the robot's log (row.commands: commands that arrived
  // during the sample ending at that row); the 20 samples after it without one latch the stop, reported in
  // the state that ends the 20th: 21 samples from the last command's, whatever the controller's timing was.
  std::uint32_t last_command_sample = 0;
  for (const RobotServerLogRow& row : srv.log) {
    if (row.commands > 0 && (row.flags & link::kSafeTorqueOff) == 0) last_command_sample = row.seq;
  }
  EXPECT_EQ(FirstStopSeq(srv), last_command_sample + 20);
}

TEST(RobotLoopback, RobotStopsAtTheLastCommandsTimeout) {
  const RobotFile robot = Robot();
  ServerThread server(robot, 0.4);
  UdpRobot link(LinkTo(server.address(), /*timeout_us=*/6'000));
  AnswerThenStop(link, 50);
  const RobotServerResult& srv = server.Join();
  ASSERT_EQ(srv.summary.first_stop_cause, "timeout");
  // Latched at the timeout after the last command before it (robot clock; the state reporting it is the
  // first sent after): stop - arrival in [timeout, timeout + T). That command is the run's last unless the
  // machine held the answers up for more than the timeout before, which stops the robot there just as well.
  // The robot's log places the arrival within a sample: row.commands counts the commands that arrived during
  // the sample ending at row.t, so arrival lies in (row.t - T, row.t].
  const double T = robot.control.sample_period;
  double last_row_with_command = -1;
  for (const RobotServerLogRow& row : srv.log) {
    if (row.t >= srv.summary.first_stop_time) break;
    if (row.commands > 0) last_row_with_command = row.t;
  }
  ASSERT_GE(last_row_with_command, 0.0);
  EXPECT_GT(srv.summary.first_stop_time - last_row_with_command, 0.006 - T - 1e-9);
  EXPECT_LT(srv.summary.first_stop_time - last_row_with_command, 0.006 + T + 1e-9);
  if (srv.summary.last_command_time < srv.summary.first_stop_time) {  // the run's last command
    EXPECT_LE(srv.summary.first_stop_time - srv.summary.last_command_time, 0.006 + T + 1e-9);
    EXPECT_GE(srv.summary.first_stop_time - srv.summary.last_command_time, 0.006 - 1e-9);
  }
}

// A fake robot: a bound socket the test drives by hand.

TEST(RobotLoopback, ControllerWatchdogAsksTheDrivesOffAndEndsTheRun) {
  FakeRobot robot;
  UdpRobot link(LinkTo(robot.socket.LocalAddress(), 20'000, /*watchdog_samples=*/10));
  std::thread connect([&] { link.Connect(); });
  EXPECT_EQ(robot.Receive().flags, 0);
  robot.Send(StateNumber(1));
  connect.join();
  robot.Send(StateNumber(2));
  link.Read();
  link.Write(Eigen::Vector2d(1.0, 1.0));
  EXPECT_EQ(robot.Receive().flags, link::kEnable);
  const std::int64_t silent_from = MonotonicNs();
  EXPECT_THROW(link.Read(), RobotLinkLost);
  const double waited = static_cast<double>(MonotonicNs() - silent_from) * 1e-9;
  // The watchdog counts 10 sample periods from the last state's arrival (which came before silent_from).
  EXPECT_GE(waited, 10 * 0.002 - 0.002);
  EXPECT_LT(waited, 10 * 0.002 + 0.05);
  const link::Command off = robot.Receive();
  EXPECT_EQ(off.flags, 0);
  EXPECT_EQ(off.tau[0], 0.0);
}

// Mutates 1-4 bytes below `protect_from` or at/after `protect_to` (a field kept intact), CRC recomputed in
// most; or random bytes of a random length.
std::vector<std::uint8_t> Mutate(std::vector<std::uint8_t> d, std::mt19937_64& rng, std::size_t protect_from,
                                 std::size_t protect_to) {
  std::uniform_int_distribution<int> byte(0, 255), pick(0, 9);
  const int kind = pick(rng);
  if (kind == 0) {
    d.resize(static_cast<std::size_t>(byte(rng)) % 100);
    for (auto& b : d) b = static_cast<std::uint8_t>(byte(rng));
    return d;
  }
  for (int m = 0, n = 1 + pick(rng) % 4; m < n; ++m) {
    std::size_t at = static_cast<std::size_t>(byte(rng)) % (d.size() - 4);
    if (at >= protect_from && at < protect_to) at = at % protect_from;
    d[at] = static_cast<std::uint8_t>(byte(rng));
  }
  if (kind > 2) testing::FixCrc(d);
  return d;
}

// Makes a (mutated) command invalid by one of the rules, chosen by `rule`, after the mutation so that it
// holds whatever the mutation did; the CRC is recomputed except for the CRC rule itself.
void Invalidate(std::vector<std::uint8_t>& d, int rule) {
  if (d.size() != link::kCommandSize) return;  // the size rule already holds
  d[6] = link::kEnable;                        // an enable command: valid, it would move the robot
  d[7] = 0;
  auto put_double = [&](std::size_t at, double v) {
    const auto b = std::bit_cast<std::array<std::uint8_t, 8>>(v);
    std::copy(b.begin(), b.end(), d.begin() + static_cast<long>(at));
  };
  switch (rule) {
    case 0:
      d[0] = 'X';
      break;  // magic
    case 1:
      d[4] = 7;
      break;  // version
    case 2:
      d[6] |= 0x40;
      break;  // unknown flag bit
    case 3:
      d[33] |= 1;
      break;  // reserved
    case 4:
      put_double(16, std::numeric_limits<double>::quiet_NaN());
      break;  // non-finite torque
    case 5:
      put_double(24, -std::numeric_limits<double>::infinity());
      break;
    case 6:
      d[12] = d[13] = d[14] = 0;
      d[15] = 0;
      break;  // timeout_us 0
    case 7:
      d[6] |= link::kRearm;
      break;  // re-arm with enable
    case 8:
      d[8] = d[9] = d[10] = 0xff;
      d[11] = 0xff;
      break;  // answers a state not sent yet
    default:
      break;  // the CRC, below
  }
  if (rule != 9) {
    testing::FixCrc(d);
  } else {
    d[36] ^= 0x5a;
  }
}

TEST(RobotLoopback, FuzzedInvalidCommandsToTheRobotMoveNothing) {
  const RobotFile robot = Robot();
  ServerThread server(robot, 10.0);
  UdpSocket fuzzer;
  // The fuzzer is the robot's peer: its enable = 0 command makes it so, and every datagram reaches the rules.
  link::Command hello;
  hello.timeout_us = 20'000;
  fuzzer.SendTo(link::Encode(hello), server.address());
  std::mt19937_64 rng(7);
  long sent = 0;
  const std::int64_t give_up = MonotonicNs() + 20'000'000'000;
  for (int burst = 0; sent < 100'000 && MonotonicNs() < give_up; ++burst) {
    for (int i = 0; i < 100; ++i, ++sent) {
      link::Command c;  // well-formed, a large torque: accepted by mistake, it would show
      c.flags = link::kEnable;
      c.seq = static_cast<std::uint32_t>(burst * 2 + i % 5);
      c.timeout_us = 20'000;
      c.tau = {25.0, -15.0};
      const auto bytes = link::Encode(c);
      std::vector<std::uint8_t> d = Mutate({bytes.begin(), bytes.end()}, rng, 40, 40);
      Invalidate(d, static_cast<int>(sent % 10));
      fuzzer.SendTo(d, server.address());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_GE(sent, 100'000);
  server.Stop();
  const RobotServerResult& srv = server.Join();
  EXPECT_EQ(srv.summary.commands_accepted, 1);  // the hello
  EXPECT_EQ(srv.summary.max_abs_torque, 0.0);
  EXPECT_GT(srv.summary.rejects.total(), 50'000);  // (the kernel may drop some of a burst)
  for (link::Reject r : {link::Reject::kSize, link::Reject::kMagic, link::Reject::kVersion,
                         link::Reject::kCrc, link::Reject::kReservedOrFlags, link::Reject::kNonFinite,
                         link::Reject::kTimeoutRange, link::Reject::kRearmWithEnable, link::Reject::kStale}) {
    EXPECT_GT(srv.summary.rejects[r], 100) << ToString(r);
  }
  // The flood never held up the robot's clock by more than a few samples.
  EXPECT_LT(srv.summary.max_lateness, 0.05);
}

TEST(RobotLoopback, FuzzedStatesToTheControllerAreRejectedOrNewer) {
  FakeRobot robot;
  UdpRobot link(LinkTo(robot.socket.LocalAddress()));
  std::thread connect([&] { link.Connect(); });
  robot.Receive();
  robot.Send(StateNumber(1));
  connect.join();
  std::mt19937_64 rng(11);
  std::uint32_t seq = 1, last_read = 1;
  long reads = 0;
  for (int i = 0; i < 100'000; ++i) {
    const auto bytes = link::Encode(StateNumber(seq));
    // The seq field (bytes 8-11) is kept: a mutation that stays valid is a duplicate, dropped as old.
    robot.socket.SendTo(Mutate({bytes.begin(), bytes.end()}, rng, 8, 12), robot.controller);
    if (i % 100 == 99) {
      robot.Send(StateNumber(++seq));
      const Measurement m = link.Read();
      ++reads;
      ASSERT_TRUE(m.q_encoder.allFinite() && m.tilt_E.allFinite());
      ASSERT_GT(link.statistics().last_seq, last_read);
      last_read = link.statistics().last_seq;
      link.Write(Eigen::Vector2d::Zero());
    }
  }
  EXPECT_EQ(reads, 1000);
  EXPECT_GT(link.statistics().rejects.total(), 50'000);
  EXPECT_GT(link.statistics().rejects[link::Reject::kOldSeq], 1000);
}

}  // namespace
}  // namespace scara
