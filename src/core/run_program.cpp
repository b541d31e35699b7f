// posix_spawn with an argument vector (run_program.hpp): no shell, no word splitting.
#include "exc/core/run_program.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

extern char** environ;

namespace exc::core {
namespace {

ProgramResult spawn_and_wait(const std::vector<std::string>& argv, std::string* out, std::size_t max_bytes) {
  ProgramResult r;
  if (argv.empty() || argv.front().empty()) {
    r.error = "no program given";
    return r;
  }
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  int pipe_fd[2] = {-1, -1};
  if (out != nullptr && ::pipe2(pipe_fd, O_CLOEXEC) != 0) {
    r.error = std::string("pipe: ") + std::strerror(errno);
    return r;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (out != nullptr) {
    posix_spawn_file_actions_adddup2(&actions, pipe_fd[1], STDOUT_FILENO);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = -1;
  // posix_spawnp searches PATH only for a bare name; a name with a '/' is taken as it is.
  const int rc = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (out != nullptr) ::close(pipe_fd[1]);
  if (rc != 0) {
    if (out != nullptr) ::close(pipe_fd[0]);
    r.error = "cannot run " + argv.front() + ": " + std::strerror(rc);
    return r;
  }
  r.started = true;
  if (out != nullptr) {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(pipe_fd[0], buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      const std::size_t keep =
          std::min(static_cast<std::size_t>(n), max_bytes - std::min(max_bytes, out->size()));
      out->append(buf, keep);  // the rest is read and dropped, so the child never blocks on us
    }
    ::close(pipe_fd[0]);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      r.error = std::string("waitpid: ") + std::strerror(errno);
      return r;
    }
  }
  if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.error = "killed by signal " + std::to_string(WTERMSIG(status));
  }
  return r;
}

}  // namespace

ProgramResult run_program(const std::vector<std::string>& argv) {
  return spawn_and_wait(argv, nullptr, 0);
}

ProgramResult run_program_capture(const std::vector<std::string>& argv, std::string& out,
                                  std::size_t max_bytes) {
  out.clear();
  return spawn_and_wait(argv, &out, max_bytes);
}

std::string describe_command(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) {
    if (!s.empty()) s += ' ';
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789_-+=/.,:@%") == std::string::npos;
    if (plain) {
      s += a;
      continue;
    }
    s += '\'';
    for (const char c : a) s += c == '\'' ? std::string("'\\''") : std::string(1, c);
    s += '\'';
  }
  return s;
}

}  // namespace exc::core
