// The controller's side of the link (hw/udp_robot.h) against a hand-driven fake robot on loopback: start-up
// with enable = 0 commands of seq 0, one command per state carrying its seq, every malformed state kind
// rejected and counted by cause, old and duplicate states dropped, gaps counted as missed, a queue of states
// read newest first. Loopback sockets and no waiting beyond milliseconds: a unit test.
#include <thread>

#include <gtest/gtest.h>

#include "link_bytes.h"

#include "fake_robot.h"

#include "scara/hw/udp_robot.h"

namespace scara {
namespace {

using testing::FakeRobot;
using testing::StateNumber;

std::vector<std::uint8_t> Bytes(const link::State& s) {
  const auto b = link::Encode(s);
  return {b.begin(), b.end()};
}

using testing::FixCrc;

// A controller connected to `robot`, whose start-up state was seq 1; the start-up commands are read.
struct Connected {
  FakeRobot robot;
  UdpRobot link;
  Connected()
      : link([&] {
          UdpRobotOptions o;
          o.robot = robot.socket.LocalAddress();
          return o;
        }()) {
    std::thread connect([&] { link.Connect(); });
    const link::Command hello = robot.Receive();
    EXPECT_EQ(hello.flags, 0);
    EXPECT_EQ(hello.seq, 0u);
    EXPECT_EQ(hello.tau[0], 0.0);
    robot.Send(Bytes(StateNumber(1)));
    connect.join();
    robot.DiscardPending();
  }
};

TEST(UdpRobot, AnswersEachStateWithOneCommandCarryingItsSeq) {
  Connected c;
  c.robot.Send(Bytes(StateNumber(2)));
  const Measurement m = c.link.Read();
  EXPECT_DOUBLE_EQ(m.t, 0.004);
  EXPECT_DOUBLE_EQ(m.q_encoder[0], 0.2);
  EXPECT_DOUBLE_EQ(m.tilt_E[1], -0.006);
  c.link.Write(Eigen::Vector2d(1.5, -0.5));
  const link::Command cmd = c.robot.Receive();
  EXPECT_EQ(cmd.flags, link::kEnable);
  EXPECT_EQ(cmd.seq, 2u);
  EXPECT_EQ(cmd.timeout_us, 20'000u);
  EXPECT_EQ(cmd.tau[0], 1.5);
  c.link.TorqueOff();
  EXPECT_EQ(c.robot.Receive().flags, 0);
}

TEST(UdpRobot, RejectsAndCountsEveryMalformedStateKind) {
  Connected c;
  const std::vector<std::uint8_t> good = Bytes(StateNumber(5));
  std::vector<std::uint8_t> d = good;
  d.pop_back();
  c.robot.Send(d);  // short
  d = good;
  d.push_back(0);
  c.robot.Send(d);  // long
  d = good;
  d[1] = 'X';
  FixCrc(d);
  c.robot.Send(d);  // magic
  d = good;
  d[4] = 9;
  FixCrc(d);
  c.robot.Send(d);  // version
  d = good;
  d[30] ^= 0x10;
  c.robot.Send(d);  // CRC
  d = good;
  d[7] = 0x80;
  FixCrc(d);
  c.robot.Send(d);  // unknown flag bit
  link::State nan = StateNumber(5);
  nan.tilt_E[0] = std::numeric_limits<double>::quiet_NaN();
  c.robot.Send(Bytes(nan));
  c.robot.Send(Bytes(StateNumber(1)));  // not newer than the start-up state
  c.robot.Send(good);
  c.robot.Send(good);  // duplicate: arrives after the one it repeats
  const Measurement m = c.link.Read();
  EXPECT_DOUBLE_EQ(m.q_encoder[0], 0.5);
  c.link.Write(Eigen::Vector2d::Zero());
  c.robot.Send(Bytes(StateNumber(6)));
  c.link.Read();
  const link::RejectCounts& r = c.link.statistics().rejects;
  EXPECT_EQ(r[link::Reject::kSize], 2);
  EXPECT_EQ(r[link::Reject::kMagic], 1);
  EXPECT_EQ(r[link::Reject::kVersion], 1);
  EXPECT_EQ(r[link::Reject::kCrc], 1);
  EXPECT_EQ(r[link::Reject::kReservedOrFlags], 1);
  EXPECT_EQ(r[link::Reject::kNonFinite], 1);
  EXPECT_EQ(r[link::Reject::kOldSeq], 2);
  EXPECT_EQ(r.total(), 9);
  EXPECT_EQ(c.link.statistics().states_missed, 3);  // 2, 3, 4 never came
}

TEST(UdpRobot, ReadsTheNewestOfQueuedStatesAndCountsTheRestSuperseded) {
  Connected c;
  for (std::uint32_t k = 2; k <= 4; ++k) c.robot.Send(Bytes(StateNumber(k)));
  std::this_thread::sleep_for(std::chrono::milliseconds(5));  // all three are in the socket
  c.link.Read();
  EXPECT_EQ(c.link.statistics().last_seq, 4u);
  EXPECT_EQ(c.link.statistics().states_superseded, 2);
  EXPECT_EQ(c.link.statistics().states_accepted, 1);
  // A state already waiting when the answer goes out: the answer was late.
  c.robot.Send(Bytes(StateNumber(5)));
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  c.link.Write(Eigen::Vector2d::Zero());
  EXPECT_EQ(c.link.statistics().answered_late, 1);
}

TEST(UdpRobot, DiscardsTheStatesQueuedBeforeTheRunWithoutCountingThem) {
  UdpRobot unconnected(UdpRobotOptions{});
  EXPECT_THROW(unconnected.last_measurement(), Error);
  EXPECT_THROW(unconnected.DiscardPending(), Error);
  Connected c;
  // The start-up state (seq 1) is the last one received until a Read.
  const Measurement start = c.link.last_measurement();
  EXPECT_DOUBLE_EQ(start.t, 0.002);
  EXPECT_DOUBLE_EQ(start.q_encoder[0], 0.1);
  // States that came during the controller's start-up work: dropped unanswered, and counted as nothing.
  for (std::uint32_t k = 2; k <= 4; ++k) c.robot.Send(Bytes(StateNumber(k)));
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const long sent = c.link.statistics().commands_sent;
  c.link.DiscardPending();
  EXPECT_EQ(c.link.statistics().commands_sent, sent);  // none of them answered
  EXPECT_DOUBLE_EQ(c.link.last_measurement().q_encoder[0], 0.4);
  EXPECT_EQ(c.link.statistics().states_accepted, 0);
  EXPECT_EQ(c.link.statistics().states_superseded, 0);
  EXPECT_EQ(c.link.statistics().states_missed, 0);
  // The run's first Read is the next new state.
  c.robot.Send(Bytes(StateNumber(5)));
  const Measurement m = c.link.Read();
  EXPECT_DOUBLE_EQ(m.q_encoder[0], 0.5);
  EXPECT_EQ(c.link.statistics().states_accepted, 1);
  EXPECT_EQ(c.link.statistics().states_missed, 0);
  EXPECT_EQ(c.link.statistics().last_seq, 5u);
}

TEST(UdpRobot, IgnoresStatesFromAnotherSource) {
  Connected c;
  UdpSocket impostor;
  impostor.SendTo(Bytes(StateNumber(50)), c.robot.controller);
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  c.robot.Send(Bytes(StateNumber(2)));
  c.link.Read();
  EXPECT_EQ(c.link.statistics().last_seq, 2u);
  EXPECT_EQ(c.link.statistics().rejects[link::Reject::kForeign], 1);
}

TEST(UdpRobot, ConnectGivesUpWithAClearError) {
  UdpSocket silent;  // bound, never answers
  silent.Bind(Loopback(0));
  UdpRobotOptions o;
  o.robot = silent.LocalAddress();
  o.connect_timeout = 0.05;
  UdpRobot link(o);
  try {
    link.Connect();
    ADD_FAILURE() << "connected to nothing";
  } catch (const RobotLinkLost& e) {
    EXPECT_NE(std::string(e.what()).find("no state from the robot at udp://" + o.robot.ToString()),
              std::string::npos)
        << e.what();
  }
  EXPECT_GE(link.statistics().commands_sent, 10);  // enable = 0 every sample period meanwhile
}

TEST(UdpRobot, RejectsOptionsOutsideTheProtocol) {
  UdpRobotOptions o;
  o.timeout_us = 1000;  // below one sample period
  EXPECT_THROW(UdpRobot{o}, Error);
  o.timeout_us = link::kMaxTimeoutUs + 1;
  EXPECT_THROW(UdpRobot{o}, Error);
  o = UdpRobotOptions{};
  o.watchdog_samples = 0;
  EXPECT_THROW(UdpRobot{o}, Error);
}

}  // namespace
}  // namespace scara
