// Helpers for the bridge tests: the loopback DDS profile, per-run domain ids and topic suffixes
// (so parallel ctest jobs and other build trees never cross-talk), waiting on a condition, and a
// child process (the real `mcpc bridge`) whose stdout is captured.
#pragma once

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <dds/dds.h>

extern char** environ;

namespace mcpc::bridge::testing {

// Points Cyclone DDS at config/dds/loopback.xml unless the caller (scripts/test) did already.
inline void use_loopback_profile() {
  setenv("CYCLONEDDS_URI", "file://" MCPC_CONFIG_DIR "/dds/loopback.xml", 0);
}

// A domain id per process, in [100, 200): ctest runs every test in its own process.
inline dds_domainid_t unique_domain(int offset) {
  return static_cast<dds_domainid_t>(100 + (static_cast<int>(getpid()) * 7 + offset) % 100);
}

inline std::string unique_suffix(const std::string& test) {
  return "/" + test + "_" + std::to_string(getpid());
}

// Polls `condition` every 5 ms until it holds or `timeout_s` passes; returns whether it held.
inline bool wait_for(const std::function<bool()>& condition, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// A child process with its stdout on a pipe; stderr is shared with the test (its log shows in
// ctest's output). The destructor kills it if it still runs.
class ChildProcess {
 public:
  explicit ChildProcess(const std::vector<std::string>& arguments) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<std::string> storage = arguments;
    std::vector<char*> argv;
    for (auto& argument : storage) argv.push_back(argument.data());
    argv.push_back(nullptr);
    const int error = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    if (error != 0) {
      close(fds[0]);
      throw std::runtime_error("could not start " + arguments.front());
    }
    stdout_fd_ = fds[0];
  }
  ~ChildProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (stdout_fd_ >= 0) close(stdout_fd_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Sends SIGTERM, reads stdout to its end and waits; returns the exit status and the output.
  std::pair<int, std::string> stop() {
    if (pid_ > 0) kill(pid_, SIGTERM);
    return finish();
  }
  std::pair<int, std::string> finish() {
    std::string output;
    char buffer[4096];
    for (;;) {
      const ssize_t count = read(stdout_fd_, buffer, sizeof buffer);
      if (count <= 0) break;
      output.append(buffer, static_cast<std::size_t>(count));
    }
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
  }

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
};

}  // namespace mcpc::bridge::testing
