#include "mcpc/rt/thread.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace mcpc::rt {

namespace {

// Touches `bytes` below the current stack frame so those pages are mapped (and, after mlockall,
// locked) before the first cycle.
[[gnu::noinline]] void prefault_stack(std::size_t bytes) {
  auto* stack = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) stack[i] = 0;
}

}  // namespace

RealtimeSetup setup_realtime(int priority, std::size_t stack_prefault_bytes) {
  RealtimeSetup setup;
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    setup.memory_locked = true;
    prefault_stack(stack_prefault_bytes);
  } else {
    setup.warning += std::string("mlockall failed (") + std::strerror(errno) +
                     "): memory may page; raise RLIMIT_MEMLOCK (LimitMEMLOCK=infinity). ";
  }
  sched_param param{};
  param.sched_priority = priority;
  const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) {
    setup.priority_set = true;
  } else {
    setup.warning += std::string("SCHED_FIFO priority ") + std::to_string(priority) + " refused (" +
                     std::strerror(rc) +
                     "): running at normal priority; grant CAP_SYS_NICE or RLIMIT_RTPRIO.";
  }
  return setup;
}

std::vector<int> allowed_cpus() {
  std::vector<int> cpus;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof(set), &set) != 0) return cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
  }
  return cpus;
}

std::string pin_thread_to_cpu(int cpu) {
  if (cpu < 0) return {};
  return pin_thread_to_cpus({cpu});
}

namespace {

std::string cpu_list(const std::vector<int>& cpus) {
  std::string list;
  for (const int cpu : cpus) {
    if (!list.empty()) list += ',';
    list += std::to_string(cpu);
  }
  return list;
}

}  // namespace

std::string pin_thread_to_cpus(const std::vector<int>& cpus) {
  if (cpus.empty()) return {};
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int cpu : cpus) {
    if (cpu < 0 || cpu >= CPU_SETSIZE) {
      return "CPU " + std::to_string(cpu) +
             " is out of range (allowed: " + cpu_list(allowed_cpus()) + ")";
    }
    CPU_SET(cpu, &set);
  }
  // pthread_setaffinity_np on the calling thread only; sched_setaffinity(0) would be the same
  // thread, but the pthread form says so.
  const int rc = ::pthread_setaffinity_np(::pthread_self(), sizeof(set), &set);
  if (rc != 0) {
    return "cannot pin to CPU " + cpu_list(cpus) + " (" + std::strerror(rc) +
           "): not online or not in this process's cpuset (allowed: " + cpu_list(allowed_cpus()) +
           ")";
  }
  return {};
}

int another_cpu(int cpu) {
  if (cpu < 0) return -1;
  for (const int other : allowed_cpus()) {
    if (other != cpu) return other;
  }
  return -1;
}

bool set_fifo_priority(pthread_t thread, int priority) noexcept {
  sched_param parameters{};
  parameters.sched_priority = priority;
  return pthread_setschedparam(thread, SCHED_FIFO, &parameters) == 0;
}

void set_cpu_affinity(const std::vector<int>& cpus) {
  if (const std::string error = pin_thread_to_cpus(cpus); !error.empty()) {
    throw std::invalid_argument(error);
  }
}

std::vector<int> parse_cpu_list(const std::string& text) {
  std::vector<int> cpus;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    if (item.empty() || item.find_first_not_of("0123456789") != std::string::npos ||
        item.size() > 4) {
      throw std::invalid_argument("CPU list '" + text + "': '" + item +
                                  "' is not a CPU number (expected e.g. 1 or 0,2)");
    }
    cpus.push_back(std::stoi(item));
    start = comma + 1;
  }
  return cpus;
}

}  // namespace mcpc::rt
