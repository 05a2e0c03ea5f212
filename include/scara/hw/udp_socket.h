// A non-blocking IPv4 UDP socket for the robot link, and the link's addresses (udp://HOST:PORT). Waiting is
// explicit: WaitReadable() blocks until a datagram is there or an absolute CLOCK_MONOTONIC deadline passes,
// so that the caller's loop owns every deadline.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace scara {

// An IPv4 address and port.
struct UdpAddress {
  sockaddr_in sin{};
  // "127.0.0.1:7700".
  std::string ToString() const;
  bool operator==(const UdpAddress& o) const {
    return sin.sin_addr.s_addr == o.sin.sin_addr.s_addr && sin.sin_port == o.sin.sin_port;
  }
};

// "udp://HOST:PORT" or "HOST:PORT" (HOST a dotted IPv4 address or "localhost"; PORT 1..65535, or 0 with
// `port_zero_allowed`: an address to bind to any free port), or scara::Error naming `what` and the rule.
UdpAddress ParseUdpAddress(const std::string& text, const std::string& what, bool port_zero_allowed = false);

// 127.0.0.1:port (port 0, to bind: any free port).
UdpAddress Loopback(std::uint16_t port);

// The monotonic clock (CLOCK_MONOTONIC), ns.
std::int64_t MonotonicNs();

class UdpSocket {
 public:
  // An unbound socket (the kernel picks a port at the first send); Bind() for a fixed one.
  UdpSocket();
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // Binds to `address` (port 0: any free port); scara::Error naming the address when it is taken.
  void Bind(const UdpAddress& address);
  // The bound (or kernel-chosen) local address.
  UdpAddress LocalAddress() const;

  // Sends one datagram; false when the kernel would not take it now (full buffer, unreachable peer): the
  // link treats that as a lost packet.
  bool SendTo(std::span<const std::uint8_t> bytes, const UdpAddress& to);
  // Receives one pending datagram into `buffer` without waiting: its size (datagrams longer than the buffer
  // report their full length, with only the buffer's part stored), or -1 when none is pending. `arrival_ns`
  // (optional): when the kernel received it, on the monotonic clock (SO_TIMESTAMPNS), so that a reader that
  // was itself held up still knows when each datagram came (the kernel turns its stamps on shortly after the
  // first socket asks: a datagram without one is stamped when read).
  long Receive(std::span<std::uint8_t> buffer, UdpAddress* from, std::int64_t* arrival_ns = nullptr);
  // Waits until a datagram is pending (true) or the monotonic clock reaches deadline_ns (false).
  bool WaitReadable(std::int64_t deadline_ns);
  // True when a datagram is pending now.
  bool Readable() { return WaitReadable(0); }

  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace scara
