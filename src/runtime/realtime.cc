#include "scara/runtime/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace scara {

bool PinThisThread(int cpu, std::string* warning) {
  if (cpu < 0) return true;
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  if (cpu >= cpus || cpu >= CPU_SETSIZE) {
    *warning =
        "not pinned to CPU " + std::to_string(cpu) + ": this machine has " + std::to_string(cpus) + " CPUs";
    return false;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  const int err = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
  if (err != 0) {
    *warning = "not pinned to CPU " + std::to_string(cpu) + ": " + std::strerror(err);
    return false;
  }
  return true;
}

RealTimeSetup SetUpRealTime(int priority, int cpu) {
  RealTimeSetup s;
  rlimit limit{};
  getrlimit(RLIMIT_MEMLOCK, &limit);
  if (limit.rlim_cur == RLIM_INFINITY || geteuid() == 0) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      s.memory_locked = true;
    } else {
      s.warnings.push_back(std::string("memory not locked: mlockall: ") + std::strerror(errno));
    }
  } else {
    s.warnings.push_back("memory not locked: RLIMIT_MEMLOCK is " + std::to_string(limit.rlim_cur) +
                         " bytes (run as root, or with ulimit -l unlimited)");
  }
  if (priority > 0) {
    sched_param p{};
    p.sched_priority = priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (err == 0) {
      s.fifo = true;
      s.priority = priority;
    } else {
      s.warnings.push_back("ordinary scheduler: SCHED_FIFO priority " + std::to_string(priority) + ": " +
                           std::strerror(err) + " (needs CAP_SYS_NICE or an rtprio limit)");
    }
  }
  std::string warning;
  if (PinThisThread(cpu, &warning))
    s.cpu = cpu;
  else
    s.warnings.push_back(warning);
  return s;
}

}  // namespace scara
