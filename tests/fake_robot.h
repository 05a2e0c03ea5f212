// A robot driven by hand for the controller side's tests: a bound loopback socket that receives commands and
// sends whatever states (or bytes) a test makes.
#pragma once

#include <array>
#include <span>

#include <gtest/gtest.h>

#include "scara/hw/robot_link.h"
#include "scara/hw/udp_socket.h"

namespace scara::testing {

struct FakeRobot {
  UdpSocket socket;
  UdpAddress controller;  // the source of the last command received
  FakeRobot() { socket.Bind(Loopback(0)); }
  // Waits up to timeout_s for a valid command and returns it decoded (a test failure when none comes).
  link::Command Receive(double timeout_s = 2.0) {
    std::array<std::uint8_t, 64> b{};
    link::Command c;
    const std::int64_t deadline = MonotonicNs() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (socket.WaitReadable(deadline)) {
      const long n = socket.Receive(b, &controller);
      if (n >= 0 && link::DecodeCommand({b.data(), static_cast<std::size_t>(n)}, &c) == link::Reject::kNone) {
        return c;
      }
    }
    ADD_FAILURE() << "no command from the controller";
    return c;
  }
  // Drops every command already sent: start-up repeats its enable = 0 command each sample period until a
  // state arrives, so a loaded machine can leave a second one queued behind the first.
  void DiscardPending() {
    std::array<std::uint8_t, 64> b{};
    while (socket.Readable()) socket.Receive(b, &controller);
  }
  void Send(std::span<const std::uint8_t> bytes) { socket.SendTo(bytes, controller); }
  void Send(const link::State& s) { Send(link::Encode(s)); }
};

// A valid state numbered `seq`: t = 2 ms per seq, q1 = 0.1 seq rad, torque enabled.
inline link::State StateNumber(std::uint32_t seq) {
  link::State s;
  s.seq = seq;
  s.t_ns = seq * 2'000'000ull;
  s.q = {0.1 * seq, 1.2};
  s.tilt_E = {0.003, -0.006};
  s.flags = link::kTorqueEnabled;
  return s;
}

}  // namespace scara::testing
