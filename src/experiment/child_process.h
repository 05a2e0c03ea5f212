// A child process of the campaign runner: started with posix_spawn (its stdout and stderr into one file),
// polled without blocking, stopped when its deadline passes. Private to the library.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace scara::internal {

struct ChildExit {
  bool exited = false;  // ended by exit(): `code` holds its status; otherwise killed by `signal`
  int code = 0;
  int signal = 0;
  bool timed_out = false;  // stopped by its deadline (then signal is SIGKILL)
};

class ChildProcess {
 public:
  // Starts `argv` (argv[0] the program's absolute path) in the folder `working_dir` with stdout and stderr
  // appended to `output_path` (relative to `working_dir`). Throws scara::Error when it cannot start.
  ChildProcess(const std::vector<std::string>& argv, const std::string& working_dir,
               const std::string& output_path, std::chrono::steady_clock::duration timeout);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  // Kills a child still running (SIGKILL to its process group: what it started too) and reaps it.
  ~ChildProcess();

  // True once the child has ended (reaped); a child past its deadline is killed here first.
  bool Poll();
  // Stops the child and its process group now (SIGTERM, then SIGKILL after `grace`) and reaps it.
  void Stop(std::chrono::steady_clock::duration grace);
  const ChildExit& exit() const { return exit_; }
  double wall_time() const;  // s from the start to the end (or to now while running)
  // When Poll stops the child if it is still running (its start plus its timeout).
  std::chrono::steady_clock::time_point deadline() const { return deadline_; }

 private:
  bool Reap(int options);

  pid_t pid_ = -1;
  bool done_ = false;
  ChildExit exit_;
  std::chrono::steady_clock::time_point start_, deadline_, end_;
};

}  // namespace scara::internal
