// Ipopt 3.11's timing statistics, switchable (ipopt_timers.cc). Every TimedTask start and end inside Ipopt
// 3.11 calls Ipopt::CpuTime(), SysTime() and WallclockTime() (getrusage and gettimeofday: dozens of system
// calls per iteration), and 3.11 has no option to turn them off (3.14's timing_statistics does). libipopt.so
// calls the three through its PLT, so an executable that defines them replaces Ipopt's. The object library
// scara_ipopt_timers (ocp/CMakeLists.txt) does that for the project's executables only, never for the
// installed library: a program of a user that links scara::ocp keeps its Ipopt as it is.
//
// Off (the default), the three return 0: Ipopt's time statistics read 0 and its max_cpu_time never fires;
// the NMPC's deadline uses its own clock (std::chrono::steady_clock, NmpcSolver). On, they compute what
// Ipopt 3.11's own do, at the same cost (for side-by-side timing in benchmarks/mpc_timing).
#pragma once

namespace scara::internal {

void SetIpoptTimingStatistics(bool on);
bool IpoptTimingStatistics();

}  // namespace scara::internal
