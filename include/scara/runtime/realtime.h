// The real-time setup of a loop thread, when the system permits it: memory locked (mlockall), SCHED_FIFO at a
// priority, and a CPU of its own. What is not permitted is skipped with a one-line warning and the ordinary
// scheduler stays: a run on an unprivileged desktop still works, only with less margin (docs/realtime.md).
#pragma once

#include <string>
#include <vector>

namespace scara {

struct RealTimeSetup {
  bool memory_locked = false;
  bool fifo = false;                  // SCHED_FIFO active
  int priority = 0;                   // its priority (0: ordinary scheduler)
  int cpu = -1;                       // the CPU the thread is pinned to (-1: not pinned)
  std::vector<std::string> warnings;  // one line per step that was not permitted
};

// Locks the process's memory (only where it cannot make later allocations fail: RLIMIT_MEMLOCK unlimited or
// root), and gives the calling thread SCHED_FIFO at `priority` (0: leave the scheduler) and CPU `cpu` (-1:
// any).
RealTimeSetup SetUpRealTime(int priority, int cpu);

// Pins the calling thread to `cpu` (-1: nothing); false with *warning set when not permitted or no such CPU.
bool PinThisThread(int cpu, std::string* warning);

}  // namespace scara
