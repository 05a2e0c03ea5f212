// The link's socket and addresses (hw/udp_socket.h): udp://HOST:PORT parsing with its errors, a loopback
// round trip, the true length of an oversized datagram, and a wait that ends at its deadline.
#include <chrono>
#include <regex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "scara/common/error.h"
#include "scara/hw/udp_socket.h"

namespace scara {
namespace {

void ExpectBad(const std::string& text, const std::string& pattern) {
  try {
    ParseUdpAddress(text, "--robot");
    ADD_FAILURE() << "accepted '" << text << "'";
  } catch (const Error& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(pattern))) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("--robot: ", 0), 0u) << e.what();
  }
}

TEST(UdpAddress, ParsesUrlsAndNamesTheRuleOfBadOnes) {
  EXPECT_EQ(ParseUdpAddress("udp://127.0.0.1:7700", "x").ToString(), "127.0.0.1:7700");
  EXPECT_EQ(ParseUdpAddress("10.0.0.2:80", "x").ToString(), "10.0.0.2:80");
  EXPECT_EQ(ParseUdpAddress("udp://localhost:1", "x").ToString(), "127.0.0.1:1");
  EXPECT_EQ(ParseUdpAddress("127.0.0.1:0", "x", /*port_zero_allowed=*/true).ToString(), "127.0.0.1:0");
  ExpectBad("udp://127.0.0.1", "expected udp://HOST:PORT");
  ExpectBad("udp://:7700", "expected udp://HOST:PORT");
  ExpectBad("udp://robot.lab:7700", "dotted IPv4 address");
  ExpectBad("udp://127.0.0.1:0", "1\\.\\.65535");
  ExpectBad("udp://127.0.0.1:65536", "1\\.\\.65535");
  ExpectBad("udp://127.0.0.1:77x", "1\\.\\.65535");
  ExpectBad("udp://127.0.0.1:-1", "1\\.\\.65535");
}

TEST(UdpSocket, RoundTripOverLoopback) {
  UdpSocket server, client;
  server.Bind(Loopback(0));
  const UdpAddress to = server.LocalAddress();
  ASSERT_NE(to.sin.sin_port, 0);
  std::vector<std::uint8_t> big(3000, 0xab), buffer(512);
  ASSERT_TRUE(client.SendTo(std::vector<std::uint8_t>{1, 2, 3}, to));
  ASSERT_TRUE(client.SendTo(big, to));
  ASSERT_TRUE(server.WaitReadable(MonotonicNs() + 1'000'000'000));
  UdpAddress from;
  EXPECT_EQ(server.Receive(buffer, &from), 3);
  EXPECT_EQ(buffer[2], 3);
  EXPECT_EQ(from.sin.sin_port, client.LocalAddress().sin.sin_port);  // (the client is bound to 0.0.0.0)
  EXPECT_EQ(from.ToString().rfind("127.0.0.1:", 0), 0u);
  ASSERT_TRUE(server.WaitReadable(MonotonicNs() + 1'000'000'000));
  EXPECT_EQ(server.Receive(buffer, &from), 3000);  // its real length, only the buffer's part stored
  EXPECT_EQ(server.Receive(buffer, &from), -1);    // nothing pending
  EXPECT_FALSE(server.Readable());
}

TEST(UdpSocket, ArrivalIsWhenTheKernelGotItNotWhenItWasRead) {
  UdpSocket server, client;
  server.Bind(Loopback(0));
  // The kernel switches its receive stamps on a little after the first socket asks for them (deferred work):
  // a datagram that arrives before that is stamped when read.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const std::int64_t sent = MonotonicNs();
  ASSERT_TRUE(client.SendTo(std::vector<std::uint8_t>{7}, server.LocalAddress()));
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  std::array<std::uint8_t, 8> buffer{};
  std::int64_t arrival = 0;
  ASSERT_EQ(server.Receive(buffer, nullptr, &arrival), 1);
  const std::int64_t read = MonotonicNs();
  EXPECT_GE(arrival, sent - 1'000'000);  // (the clocks' offset is read at a slightly different instant)
  EXPECT_LT(arrival - sent, 10'000'000);
  EXPECT_GT(read - arrival, 25'000'000);
}

TEST(UdpSocket, WaitEndsAtItsDeadline) {
  UdpSocket s;
  s.Bind(Loopback(0));
  const std::int64_t start = MonotonicNs();
  EXPECT_FALSE(s.WaitReadable(start + 20'000'000));
  EXPECT_GE(MonotonicNs() - start, 20'000'000);
  EXPECT_FALSE(s.WaitReadable(start));  // a deadline in the past returns at once
}

TEST(UdpSocket, BindingATakenPortIsAnErrorNamingIt) {
  UdpSocket a, b;
  a.Bind(Loopback(0));
  const UdpAddress taken = a.LocalAddress();
  try {
    b.Bind(taken);
    ADD_FAILURE() << "bound a taken port";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot bind udp://" + taken.ToString()), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace scara
