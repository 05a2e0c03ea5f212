#include "scara/hw/udp_socket.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "scara/common/error.h"

namespace scara {

std::string UdpAddress::ToString() const {
  char host[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &sin.sin_addr, host, sizeof host);
  return std::string(host) + ":" + std::to_string(ntohs(sin.sin_port));
}

UdpAddress ParseUdpAddress(const std::string& text, const std::string& what, bool port_zero_allowed) {
  std::string rest = text;
  if (rest.rfind("udp://", 0) == 0) rest = rest.substr(6);
  const std::size_t colon = rest.rfind(':');
  SCARA_THROW_UNLESS(colon != std::string::npos && colon > 0 && colon + 1 < rest.size(),
                     what << ": expected udp://HOST:PORT (e.g. udp://127.0.0.1:7700), got '" << text << "'");
  std::string host = rest.substr(0, colon);
  const std::string port_text = rest.substr(colon + 1);
  if (host == "localhost") host = "127.0.0.1";
  UdpAddress a;
  a.sin.sin_family = AF_INET;
  SCARA_THROW_UNLESS(inet_pton(AF_INET, host.c_str(), &a.sin.sin_addr) == 1,
                     what << ": the host must be a dotted IPv4 address or localhost, got '" << host << "'");
  long port = -1;
  try {
    std::size_t used = 0;
    port = std::stol(port_text, &used);
    if (used != port_text.size()) port = -1;
  } catch (const std::exception&) {
    port = -1;
  }
  const long lowest = port_zero_allowed ? 0 : 1;
  SCARA_THROW_UNLESS(port >= lowest && port <= 65535, what << ": the port must be an integer in " << lowest
                                                           << "..65535, got '" << port_text << "'");
  a.sin.sin_port = htons(static_cast<std::uint16_t>(port));
  return a;
}

UdpAddress Loopback(std::uint16_t port) {
  UdpAddress a;
  a.sin.sin_family = AF_INET;
  a.sin.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin.sin_port = htons(port);
  return a;
}

std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

UdpSocket::UdpSocket() {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  SCARA_THROW_UNLESS(fd_ >= 0, "UdpSocket: socket() failed: " << std::strerror(errno));
  const int on = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);  // without it: arrival = when read
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpSocket::Bind(const UdpAddress& address) {
  SCARA_THROW_UNLESS(::bind(fd_, reinterpret_cast<const sockaddr*>(&address.sin), sizeof address.sin) == 0,
                     "cannot bind udp://" << address.ToString() << ": " << std::strerror(errno));
}

UdpAddress UdpSocket::LocalAddress() const {
  UdpAddress a;
  socklen_t len = sizeof a.sin;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a.sin), &len);
  return a;
}

bool UdpSocket::SendTo(std::span<const std::uint8_t> bytes, const UdpAddress& to) {
  const ssize_t n =
      ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&to.sin), sizeof to.sin);
  return n == static_cast<ssize_t>(bytes.size());
}

long UdpSocket::Receive(std::span<std::uint8_t> buffer, UdpAddress* from, std::int64_t* arrival_ns) {
  UdpAddress source;
  iovec io{buffer.data(), buffer.size()};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  msghdr msg{};
  msg.msg_name = &source.sin;
  msg.msg_namelen = sizeof source.sin;
  msg.msg_iov = &io;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  // MSG_TRUNC: the datagram's real length, so that an oversized one is seen as such.
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_TRUNC);
  if (n < 0) return -1;
  if (from != nullptr) *from = source;
  if (arrival_ns != nullptr) {
    // The kernel's stamp is on CLOCK_REALTIME; the two clocks' offset, read now, moves it to CLOCK_MONOTONIC.
    *arrival_ns = MonotonicNs();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec stamp{}, real{};
        std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
        clock_gettime(CLOCK_REALTIME, &real);
        const std::int64_t age = (static_cast<std::int64_t>(real.tv_sec) - stamp.tv_sec) * 1'000'000'000 +
                                 (real.tv_nsec - stamp.tv_nsec);
        if (age >= 0 && age < 10'000'000'000) *arrival_ns -= age;
      }
    }
  }
  return static_cast<long>(n);
}

bool UdpSocket::WaitReadable(std::int64_t deadline_ns) {
  for (;;) {
    const std::int64_t left = deadline_ns - MonotonicNs();
    timespec timeout{};
    if (left > 0) {
      timeout.tv_sec = static_cast<time_t>(left / 1'000'000'000);
      timeout.tv_nsec = static_cast<long>(left % 1'000'000'000);
    }
    pollfd p{fd_, POLLIN, 0};
    const int r = ::ppoll(&p, 1, &timeout, nullptr);
    if (r > 0) return true;
    if (r == 0) return false;
    if (errno != EINTR) return false;
    if (left <= 0) return false;
  }
}

}  // namespace scara
