// Definitions of Ipopt::CpuTime, SysTime and WallclockTime that take the place of libipopt.so's in the
// executables this object is linked into (ipopt_timers.h). The signatures are those of coin/IpUtils.hpp.
#include "ipopt_timers.h"

#include <sys/resource.h>
#include <sys/time.h>

#include <atomic>

#include <coin/IpUtils.hpp>

namespace scara::internal {
namespace {
std::atomic<bool> timing_on{false};
double Seconds(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}
}  // namespace

void SetIpoptTimingStatistics(bool on) { timing_on.store(on, std::memory_order_relaxed); }
bool IpoptTimingStatistics() { return timing_on.load(std::memory_order_relaxed); }

}  // namespace scara::internal

namespace Ipopt {

// As Ipopt 3.11 (IpUtils.cpp): the process's user and system CPU time by getrusage, and the wall clock
// since the first call by gettimeofday; 0 while the statistics are off.
Number CpuTime() {
  if (!scara::internal::IpoptTimingStatistics()) return 0.0;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return scara::internal::Seconds(usage.ru_utime);
}

Number SysTime() {
  if (!scara::internal::IpoptTimingStatistics()) return 0.0;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return scara::internal::Seconds(usage.ru_stime);
}

Number WallclockTime() {
  if (!scara::internal::IpoptTimingStatistics()) return 0.0;
  static const double first = [] {
    timeval t{};
    gettimeofday(&t, nullptr);
    return scara::internal::Seconds(t);
  }();
  timeval t{};
  gettimeofday(&t, nullptr);
  return scara::internal::Seconds(t) - first;
}

}  // namespace Ipopt
