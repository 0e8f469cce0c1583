// Real-time hygiene for a thread: locked memory, a SCHED_FIFO priority when permitted, and the
// CPUs it runs on. Set-up time only: these allocate (on error) and make system calls.
#pragma once

#include <pthread.h>

#include <cstddef>
#include <string>
#include <vector>

namespace mcpc::rt {

struct RealtimeSetup {
  bool memory_locked = false;  // mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  bool priority_set = false;   // SCHED_FIFO at the requested priority succeeded
  std::string warning;         // empty when both succeeded; otherwise why not (not an error)
};

// Locks memory, touches `stack_prefault_bytes` of the calling thread's stack (so the cycle never
// takes a page fault growing it) and sets SCHED_FIFO `priority` on the calling thread when
// permitted. Never throws: without the privilege (CAP_SYS_NICE / RLIMIT_RTPRIO /
// RLIMIT_MEMLOCK) the thread runs as it is and `warning` says what could not be done.
RealtimeSetup setup_realtime(int priority, std::size_t stack_prefault_bytes = 256 * 1024);

// Gives `thread` the SCHED_FIFO policy at `priority` (1..99). Returns false, leaving the thread as
// it was, when the system refuses (no CAP_SYS_NICE / RT budget).
bool set_fifo_priority(pthread_t thread, int priority) noexcept;

// Pins the calling thread to CPU `cpu` (sched_setaffinity): on the robot, the core isolated for
// the servo thread (isolcpus). Returns an empty string on success, otherwise why not (no such
// CPU, or not in this process's cpuset), naming the CPU and the CPUs that are allowed.
// `cpu` < 0 leaves the affinity as it is.
std::string pin_thread_to_cpu(int cpu);
// The same for a set of CPUs (empty: leaves the affinity as it is). Threads the calling thread
// creates afterwards inherit the set.
std::string pin_thread_to_cpus(const std::vector<int>& cpus);
// pin_thread_to_cpus, throwing std::invalid_argument with its message on failure.
void set_cpu_affinity(const std::vector<int>& cpus);

// CPUs the calling thread may run on (its affinity mask), in increasing order.
std::vector<int> allowed_cpus();

// The first CPU of allowed_cpus() other than `cpu`, for work that must not share the servo
// thread's CPU (the drives of a simulated bus); -1 when `cpu` < 0 (nothing is pinned) or there is
// no other.
int another_cpu(int cpu);

// "1" or "0,2" -> {1} or {0, 2}; throws std::invalid_argument on anything else.
std::vector<int> parse_cpu_list(const std::string& text);

}  // namespace mcpc::rt
