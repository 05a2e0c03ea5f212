#include "child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>

#include "scara/common/error.h"

extern char** environ;

namespace scara::internal {

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& working_dir,
                           const std::string& output_path, std::chrono::steady_clock::duration timeout) {
  SCARA_THROW_UNLESS(!argv.empty(), "a child process needs a program");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addchdir_np(&actions, working_dir.c_str());
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, output_path.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  // Its own process group: a terminal's Ctrl-C reaches the campaign runner, which stops the children itself.
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  start_ = std::chrono::steady_clock::now();
  deadline_ = start_ + timeout;
  const int error = posix_spawn(&pid_, args[0], &actions, &attributes, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  SCARA_THROW_UNLESS(error == 0, argv[0] << ": cannot start the process: " << std::strerror(error));
}

ChildProcess::~ChildProcess() {
  if (!done_ && pid_ > 0) {
    ::kill(-pid_, SIGKILL);
    Reap(0);
  }
}

bool ChildProcess::Reap(int options) {
  int status = 0;
  pid_t r;
  do {
    r = ::waitpid(pid_, &status, options);
  } while (r < 0 && errno == EINTR);
  if (r != pid_) return false;
  done_ = true;
  end_ = std::chrono::steady_clock::now();
  exit_.exited = WIFEXITED(status);
  exit_.code = WIFEXITED(status) ? WEXITSTATUS(status) : 0;
  exit_.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return true;
}

bool ChildProcess::Poll() {
  if (done_) return true;
  if (Reap(WNOHANG)) return true;
  if (std::chrono::steady_clock::now() >= deadline_) {
    exit_.timed_out = true;
    ::kill(-pid_, SIGKILL);
    Reap(0);
    return true;
  }
  return false;
}

void ChildProcess::Stop(std::chrono::steady_clock::duration grace) {
  if (done_) return;
  ::kill(-pid_, SIGTERM);
  const auto until = std::chrono::steady_clock::now() + grace;
  while (!Reap(WNOHANG)) {
    if (std::chrono::steady_clock::now() >= until) {
      ::kill(-pid_, SIGKILL);
      Reap(0);
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

double ChildProcess::wall_time() const {
  const auto end = done_ ? end_ : std::chrono::steady_clock::now();
  return std::chrono::duration<double>(end - start_).count();
}

}  // namespace scara::internal
