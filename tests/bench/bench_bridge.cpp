// `mcpc bench bridge [--json] [--seconds N]`: cycle jitter of the bridge's servo loop through
// HardwareInterface and the HRP-2 CAN layer, over one socket pair per bus with the simulated
// CiA 402 drives answering on their own thread, at 200 Hz and 1 kHz.
//
// Each cycle: wait_for_period (absolute deadline; RPDOs + SYNC out), read (state PDOs in),
// a reference step, write. Jitter = wake-up time (taken before any frame is sent) minus the
// deadline. A missed deadline is a cycle
// whose work ended after the next deadline, or a wake-up after it.
//
// The 1 kHz run skips the bus-load check: socket pairs have no bit rate, and 30 drives at 1 kHz
// would need about 3.3 Mbit/s per bus (CAN FD); that figure measures the software path only.
#include <fcntl.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "can_rig.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/periodic_timer.hpp"
#include "mcpc/rt/thread.hpp"

namespace {

namespace rt = mcpc::rt;
using mcpc::hardware::LifecycleState;
using mcpc::hardware::Result;

struct Figures {
  double rate_hz = 0.0;
  double p50_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  long missed = 0;
  long cycles = 0;
  long faulted_cycles = 0;  // cycles that did not return ok (stale state on a loaded machine)
  double read_p50_us = 0.0;
  double read_p99_us = 0.0;
  int servo_cpu = -1;   // pinned to, or -1
  int drives_cpu = -1;  // simulator pinned to, or -1
  // Where the late cycles (missed, or woken more than late_threshold_us after the deadline) lost
  // their time, from the servo thread's own accounting; every late cycle counts once, under the
  // first cause that applies (see attribute()).
  struct Causes {
    long runnable_wait = 0;  // runnable, but the guest ran something else on the CPU
    long clock_gap = 0;      // on the CPU polling the clock, and time jumped: vCPU not running
    long woke_late = 0;      // sleep ended late, no runnable wait seen: timer or CPU came late
    long drives_late = 0;    // the simulated drives answered the SYNC late (or not at all)
    long work = 0;           // none of those: the cycle's own work
  };
  Causes missed_causes;
  long late_cycles = 0;
  Causes late_causes;
};

constexpr double late_threshold_us = 200.0;  // issue 5's bar for the 99th percentile
constexpr double cause_threshold_us = 100.0;
constexpr double drives_late_us = 1000.0;  // they normally begin about 250 µs after the wake-up

// The kernel's per-thread scheduler accounting (/proc/<pid>/task/<tid>/schedstat): time on a
// CPU, time runnable but waiting for one, and timeslices run. Read with one pread per cycle.
struct SchedStat {
  std::int64_t run_ns = 0;
  std::int64_t wait_ns = 0;
  std::uint64_t slices = 0;
};

class SchedStatReader {
 public:
  explicit SchedStatReader(int tid) {
    const std::string path = "/proc/self/task/" + std::to_string(tid) + "/schedstat";
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  }
  ~SchedStatReader() {
    if (fd_ >= 0) ::close(fd_);
  }
  SchedStatReader(const SchedStatReader&) = delete;
  SchedStatReader& operator=(const SchedStatReader&) = delete;
  SchedStat read() const {
    SchedStat s;
    char buffer[96];
    if (fd_ < 0) return s;
    const ssize_t got = ::pread(fd_, buffer, sizeof(buffer) - 1, 0);
    if (got <= 0) return s;
    buffer[got] = '\0';
    char* end = buffer;
    s.run_ns = std::strtoull(end, &end, 10);
    s.wait_ns = std::strtoull(end, &end, 10);
    s.slices = std::strtoull(end, &end, 10);
    return s;
  }

 private:
  int fd_ = -1;
};

// One cycle as seen from both threads, for --trace (all times CLOCK_MONOTONIC ns).
struct CycleTrace {
  std::int64_t deadline = 0;
  std::int64_t sleep_return = 0;  // clock_nanosleep returned (target: deadline - spin)
  std::int64_t wake = 0;
  std::int64_t spin_gap = 0;  // longest gap between two clock reads while polling
  std::int64_t spin_gap_end = 0;
  std::int64_t after_read = 0;
  std::int64_t end = 0;
  SchedStat servo;  // at `end`
  SchedStat drives;
  long servo_voluntary = 0;  // context switches of the servo thread, at `end`
  long servo_involuntary = 0;
  int servo_cpu = -1;   // at `end`
  int drives_cpu = -1;  // where the simulator answered this cycle's SYNC
  std::int64_t drives_sync = 0;
  bool missed = false;
};

// Which cause a late cycle is counted under, from the deltas since the previous cycle's end
// (one sleep + one cycle of the servo thread), checked in this order:
//  - runnable_wait: the kernel accounted the thread runnable but not running for more than
//    cause_threshold_us (another thread at equal or higher priority, or a lower-priority task in
//    a non-preemptible kernel section) — the guest's scheduler, or on a VM a vCPU the host
//    stopped while the thread was queued on it;
//  - clock_gap: while polling the clock before the deadline (user mode, on its CPU, no
//    involuntary context switch) two consecutive reads were more than cause_threshold_us apart:
//    the guest ran nothing else there, so the virtual CPU itself was not running — the host;
//  - woke_late: clock_nanosleep returned more than cause_threshold_us after its target with no
//    runnable wait accounted: the timer interrupt came late (a vCPU the host did not resume), or
//    the CPU was held by a task in a non-preemptible kernel section whose wait the kernel's
//    accounting did not see (on PREEMPT_NONE the wake-up and the switch can share one stale
//    runqueue clock). Only a kernel trace tells these apart (hardware/README.md);
//  - drives_late: the drive simulator (the test harness, on its own CPU) began answering this
//    cycle's SYNC more than drives_late_us after the wake-up, or not before the cycle ended;
//  - work: none of those; the cycle's own work.
template <typename Trace>
long Figures::Causes::*attribute(const Trace& t, const Trace& before, std::int64_t spin_ns,
                                 std::int64_t period_ns) {
  const double wait_us = static_cast<double>(t.servo.wait_ns - before.servo.wait_ns) * 1e-3;
  const long involuntary = t.servo_involuntary - before.servo_involuntary;
  const std::int64_t sleep_target = t.deadline - std::min(spin_ns, period_ns / 2);
  const double sleep_late_us = t.sleep_return > sleep_target
                                   ? static_cast<double>(t.sleep_return - sleep_target) * 1e-3
                                   : 0.0;
  if (wait_us > cause_threshold_us) return &Figures::Causes::runnable_wait;
  if (static_cast<double>(t.spin_gap) * 1e-3 > cause_threshold_us && involuntary == 0) {
    return &Figures::Causes::clock_gap;
  }
  if (sleep_late_us > cause_threshold_us) return &Figures::Causes::woke_late;
  if (t.drives_sync < t.wake ||
      static_cast<double>(t.drives_sync - t.wake) * 1e-3 > drives_late_us) {
    return &Figures::Causes::drives_late;
  }
  return &Figures::Causes::work;
}

Figures run(double rate_hz, double seconds, int rt_priority, std::int64_t spin_ns, int servo_cpu,
            int drives_cpu, std::FILE* trace) {
  auto config = mcpc::hardware::testing::test_config(0.2);
  config.rate_hz = rate_hz;
  const bool real_bus_rate = rate_hz <= 200.0;
  mcpc::hardware::testing::CanRig rig(config, /*threaded=*/false, /*check_bus_load=*/real_bus_rate);
  // The drives are hardware on the far side of the bus: their simulator runs at a real-time
  // priority just below the servo loop's, so the machine's other load does not delay them, and
  // on another CPU than the servo thread's, so the two do not take turns on one CPU (a context
  // switch pair per state PDO).
  const std::string pin_error = rig.simulator->start(rt_priority - 1, drives_cpu);
  if (!pin_error.empty()) {
    std::cerr << "mcpc bench bridge: warning: drive simulator: " << pin_error << "\n";
  }
  rig.threaded_ = true;
  rig.can_backend->set_wake_spin(spin_ns);
  rig.bring_up();
  const auto cycles = static_cast<std::size_t>(seconds * rate_hz);
  std::vector<double> jitter_us(cycles, 0.0);
  std::vector<double> read_us(cycles, 0.0);
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
  auto& hw = *rig.iface;
  auto& backend = hw.backend();
  Figures f;
  f.rate_hz = rate_hz;
  const double q3 = rig.command.position_rad[3];
  const auto& timer = rig.can_backend->timer();
  std::vector<CycleTrace> traces(cycles);
  const SchedStatReader servo_stat(static_cast<int>(::gettid()));
  const SchedStatReader drives_stat(rig.simulator->thread_id());
  for (std::size_t k = 0; k < cycles; ++k) {
    const Result waited = hw.wait_for_period();
    const std::int64_t wake = backend.last_wake_ns();  // before the SYNC and RPDOs went out
    const std::int64_t deadline = backend.last_deadline_ns();
    const Result read = hw.read(rig.state);
    const std::int64_t after_read = rt::monotonic_ns();
    rig.command.position_rad[3] =
        q3 + 0.05 * std::sin(2.0 * M_PI * 0.5 * static_cast<double>(k) / rate_hz);
    const Result written = hw.write(rig.command);
    const std::int64_t end = rt::monotonic_ns();
    jitter_us[k] = static_cast<double>(wake - deadline) * 1e-3;
    read_us[k] = static_cast<double>(after_read - wake) * 1e-3;  // frames out + state PDOs in
    const bool missed = waited == Result::deadline_missed || end >= deadline + period_ns;
    if (missed) ++f.missed;
    {
      CycleTrace& t = traces[k];
      t.deadline = deadline;
      t.sleep_return = timer.sleep_return_ns();
      t.wake = wake;
      t.spin_gap = timer.spin_max_gap_ns();
      t.spin_gap_end = timer.spin_max_gap_end_ns();
      t.after_read = after_read;
      t.end = end;
      t.servo = servo_stat.read();
      t.drives = drives_stat.read();
      rusage usage{};
      (void)::getrusage(RUSAGE_THREAD, &usage);
      t.servo_voluntary = usage.ru_nvcsw;
      t.servo_involuntary = usage.ru_nivcsw;
      t.servo_cpu = ::sched_getcpu();
      t.drives_cpu = rig.simulator->last_sync_cpu();
      t.drives_sync = rig.simulator->last_sync_ns();
      t.missed = missed;
    }
    if (read != Result::ok || written != Result::ok) ++f.faulted_cycles;
    if (hw.state() == LifecycleState::error) {
      // Keep measuring the loop; a stale cycle under load must not end the benchmark.
      (void)hw.clear_alarms();
      (void)hw.activate();
    }
  }
  for (std::size_t k = 1; k < traces.size(); ++k) {
    const CycleTrace& t = traces[k];
    const bool late = static_cast<double>(t.wake - t.deadline) * 1e-3 > late_threshold_us;
    if (!late && !t.missed) continue;
    const auto cause = attribute(t, traces[k - 1], spin_ns, period_ns);
    if (t.missed) ++(f.missed_causes.*cause);
    ++f.late_cycles;
    ++(f.late_causes.*cause);
  }
  for (const CycleTrace& t : traces) {
    if (trace == nullptr) break;
    std::fprintf(
        trace,
        "%.0f,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%llu,%ld,%ld,%d,"
        "%d,%llu,%d,%llu\n",
        rate_hz, static_cast<unsigned long long>(t.deadline),
        static_cast<unsigned long long>(t.sleep_return), static_cast<unsigned long long>(t.wake),
        static_cast<unsigned long long>(t.spin_gap), static_cast<unsigned long long>(t.after_read),
        static_cast<unsigned long long>(t.end), static_cast<unsigned long long>(t.servo.run_ns),
        static_cast<unsigned long long>(t.servo.wait_ns),
        static_cast<unsigned long long>(t.servo.slices),
        static_cast<unsigned long long>(t.drives.run_ns),
        static_cast<unsigned long long>(t.drives.wait_ns),
        static_cast<unsigned long long>(t.drives.slices), static_cast<unsigned long long>(spin_ns),
        t.servo_voluntary, t.servo_involuntary, t.servo_cpu, t.drives_cpu,
        static_cast<unsigned long long>(t.drives_sync), t.missed ? 1 : 0,
        static_cast<unsigned long long>(t.spin_gap_end));
  }
  f.cycles = static_cast<long>(cycles);
  f.p50_us = mcpc::bench::percentile(jitter_us, 0.50);
  f.p99_us = mcpc::bench::percentile(jitter_us, 0.99);
  f.max_us = mcpc::bench::percentile(jitter_us, 1.0);
  f.read_p50_us = mcpc::bench::percentile(read_us, 0.50);
  f.read_p99_us = mcpc::bench::percentile(read_us, 0.99);
  f.servo_cpu = servo_cpu;
  f.drives_cpu = pin_error.empty() ? drives_cpu : -1;
  return f;
}

std::string causes_json(const Figures::Causes& c) {
  return "{\"runnable_wait\": " + std::to_string(c.runnable_wait) +
         ", \"clock_gap\": " + std::to_string(c.clock_gap) +
         ", \"woke_late\": " + std::to_string(c.woke_late) +
         ", \"drives_late\": " + std::to_string(c.drives_late) +
         ", \"work\": " + std::to_string(c.work) + "}";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli(
      "Bridge servo-loop jitter over the simulated HRP-2 CAN chain (CAN backend, socket "
      "pairs, simulated drives on another thread), at 200 and 1000 Hz.",
      "mcpc bench bridge");
  bool json = false;
  double seconds = 30.0, spin_us = 0.0, rate_hz = 0.0;
  int servo_cpu_option = -1, drives_cpu_option = -1;
  std::string trace_path;
  cli.add_flag("--json", json, "print the summary as one JSON object");
  cli.add_option("--seconds", seconds, "seconds per rate")
      ->check(mcpc::cli::positive)
      ->capture_default_str();
  // Sleep to N µs before each deadline and poll the clock for the rest; without it the
  // configuration's wake_spin_us (config/hardware/hrp2.yaml) applies.
  CLI::Option* spin_option =
      cli.add_option("--spin-us", spin_us, "µs of clock polling before each deadline")
          ->check(mcpc::cli::non_negative);
  // One CSV line per measured cycle (timestamps, scheduler accounting of the servo and simulator
  // threads), to attribute every late cycle afterwards.
  cli.add_option("--trace", trace_path, "CSV file of every measured cycle");
  CLI::Option* rate_option =
      cli.add_option("--rate", rate_hz, "only this rate (default: 200 and 1000)")
          ->check(mcpc::cli::positive);
  // The servo thread runs on the configuration's servo_cpu unless --servo-cpu; the drive
  // simulator on --drives-cpu, by default the first other CPU this process may use.
  CLI::Option* servo_option =
      cli.add_option("--servo-cpu", servo_cpu_option, "CPU of the servo thread (-1: not pinned)")
          ->check(CLI::Range(-1, 4095));
  CLI::Option* drives_option =
      cli.add_option("--drives-cpu", drives_cpu_option, "CPU of the drive simulator")
          ->check(CLI::Range(-1, 4095));
  if (const auto done = mcpc::bench::parse_command_line(cli, argc, argv, false)) return *done;
  const std::int64_t spin_ns =
      spin_option->count() == 0 ? static_cast<std::int64_t>(std::llround(
                                      1000.0 * mcpc::hardware::testing::test_config().wake_spin_us))
                                : static_cast<std::int64_t>(std::llround(1000.0 * spin_us));
  std::FILE* trace = nullptr;
  if (!trace_path.empty()) {
    trace = std::fopen(trace_path.c_str(), "w");
    if (trace == nullptr) {
      std::cerr << "mcpc bench bridge: cannot write " << trace_path << "\n";
      return 2;
    }
    std::fprintf(trace,
                 "rate_hz,deadline,sleep_return,wake,spin_gap,after_read,end,servo_run,servo_wait,"
                 "servo_slices,drives_run,drives_wait,drives_slices,spin_ns,servo_nvcsw,"
                 "servo_nivcsw,servo_cpu,drives_cpu,drives_sync,missed,spin_gap_end\n");
  }
  std::vector<double> rates = {200.0, 1000.0};
  if (rate_option->count() > 0) rates = {rate_hz};
  const auto config = mcpc::hardware::testing::test_config();
  const bool servo_given = servo_option->count() > 0;
  const int servo_cpu = servo_given ? servo_cpu_option : config.servo_cpu;
  const int drives_cpu =
      drives_option->count() > 0 ? drives_cpu_option : rt::another_cpu(servo_cpu);
  if (const std::string error = rt::pin_thread_to_cpu(servo_cpu); !error.empty()) {
    std::cerr << "mcpc bench bridge: "
              << (servo_given ? "--servo-cpu: " : config.source + ": servo_cpu: ") << error << "\n";
    return 2;
  }
  const int rt_priority = 80;
  const auto realtime = rt::setup_realtime(rt_priority);
  if (!realtime.warning.empty()) {
    std::cerr << "mcpc bench bridge: warning: " << realtime.warning << "\n";
  }
  std::vector<Figures> all;
  for (double rate : rates) {
    all.push_back(run(rate, seconds, rt_priority, spin_ns, servo_cpu, drives_cpu, trace));
  }
  if (trace != nullptr) std::fclose(trace);
  if (json) {
    std::printf("{\"results\": [");
    for (std::size_t i = 0; i < all.size(); ++i) {
      const Figures& f = all[i];
      std::printf(
          "%s{\"rate_hz\": %.0f, \"jitter_p50_us\": %.1f, \"jitter_p99_us\": %.1f, "
          "\"jitter_max_us\": %.1f, \"missed\": %ld, \"missed_causes\": %s, "
          "\"late_cycles\": %ld, \"late_causes\": %s, \"cycles\": %ld, "
          "\"faulted_cycles\": %ld, \"read_p50_us\": %.1f, \"read_p99_us\": %.1f, "
          "\"seconds\": %.1f, \"spin_us\": %.0f, \"servo_cpu\": %d, \"drives_cpu\": %d, "
          "\"memory_locked\": %s, \"rt_priority\": %s}",
          i == 0 ? "" : ", ", f.rate_hz, f.p50_us, f.p99_us, f.max_us, f.missed,
          causes_json(f.missed_causes).c_str(), f.late_cycles, causes_json(f.late_causes).c_str(),
          f.cycles, f.faulted_cycles, f.read_p50_us, f.read_p99_us, seconds,
          static_cast<double>(spin_ns) * 1e-3, f.servo_cpu, f.drives_cpu,
          realtime.memory_locked ? "true" : "false", realtime.priority_set ? "true" : "false");
    }
    std::printf("]}\n");
  } else {
    std::printf("%8s %10s %10s %10s %8s %8s %10s  %s\n", "rate_hz", "p50_us", "p99_us", "max_us",
                "missed", "faulted", "read_p99", "missed causes");
    for (const Figures& f : all) {
      std::printf("%8.0f %10.1f %10.1f %10.1f %8ld %8ld %10.1f  %s\n", f.rate_hz, f.p50_us,
                  f.p99_us, f.max_us, f.missed, f.faulted_cycles, f.read_p99_us,
                  causes_json(f.missed_causes).c_str());
    }
  }
  return 0;
}
