// `mcpc bench dds [--json] [--seconds N] [--rates 200,1000] [--rounds N] [--cpu LIST]
// [--far-cpu LIST] [--send direct|decoupled] [--receive listener|waitset] [--series LIST]`: DDS
// round trips over the loopback profile at each rate, for the bridge and, in the same run, for
// three references that take parts of it away.
//
// bridge:  this process (the controller) writes a joint reference -> a real
//          `mcpc bridge --backend loopback --tick reference` process (receive on Cyclone's thread,
//          validation, slot, servo tick, loopback write/read, slot, state sender thread) -> the
//          sensor_msgs JointState comes back to this process's receive thread. The loopback
//          backend echoes the commanded position, so joint 0 carries the sequence number and every
//          state is matched to its reference; a reference without its state is lost.
// echo:    the same two messages, but the far end (this program with --echo) writes the state
//          from its reference listener, as ddsperf's pong does: no servo thread, no hand-over.
//          bridge - echo is what the bridge's decoupled servo path costs.
// handoffs: no DDS. Two threads of this program (on the far ends' CPUs) hand a time stamp to
//          each other through EventCounter, the futex the bridge's hand-overs use, once per
//          period: two thread hand-overs, which is what the bridge's path has more than the
//          echo's (receive thread -> servo thread -> state sender), with nothing else. On a
//          given machine, bridge - echo cannot be less than this.
// ddsperf: `ddsperf ping R Hz` against `ddsperf pong` on the same profile (its KS topic, minimal
//          payload); ddsperf_sized: the same with a 1 kB payload, about the size of our
//          messages. ddsperf prints half round trips: its ping records (arrival time - the
//          ping's source timestamp) / 2 (update_roundtrip in ddsperf.c), so every figure it
//          prints is doubled here to give the round trip that the bridge's figures are; lost =
//          pings that timed out.
//
// Percentiles. ddsperf prints them per second only, so every series' p50_us and p99_us are the
// medians, over the run's 1 s windows, of each window's p50 and p99, and max_us is the largest
// round trip: the same statistic for all, which is what the ratios compare. For the series this
// program times itself (bridge, echo, handoffs), p50_us_all and p99_us_all are the percentiles of
// all the run's round trips pooled; a p99 over 30 s pooled counts the worst seconds in full, where
// the median of the windows' p99s does not, so it is the larger and stricter of the two, and it has
// no ddsperf counterpart.
//
// --send: how the controller writes its references: `direct` (default; on its own sending thread,
// as ddsperf's ping does) or `decoupled` (through a Publisher's sender thread, as a real-time
// reference sampler would). --cpu pins this process before any thread exists, and with it every
// process it starts (bridge, echo, ddsperf): all four measurements on the same CPUs. --far-cpu
// pins only the far ends (the bridge, the echo, ddsperf pong; through taskset), so that the
// controller side and the robot side can be given CPUs of their own. --bridge-priority N runs the
// bridge with realtime_priority N (servo thread SCHED_FIFO N, its state sender N - 2), as the
// robot's configuration does (config/dds/README.md); 0, the default, leaves it as bridge.yaml.
// --receive selects how the bridge and this controller take samples (listener: the bridge's
// default, on Cyclone's receive threads; waitset: their own waitset threads; see endpoint.hpp).
// --series picks which of bridge, ddsperf, ddsperf_sized, echo and handoffs run (default all,
// in that order); the text output gives each one's p50 and p99 as multiples of ddsperf's. --rounds
// N (default 6): each series runs N times for seconds / N, the series taking turns, and the figures
// pool all rounds; on a shared VM whose speed drifts over minutes this keeps the ratios honest.
//
// stdout: {"bridge": [...], "ddsperf": [...], "ddsperf_sized": [...], "echo": [...],
// "handoffs": [...], "cpu", "far_cpu", "bridge_priority", "rounds", "controller_send",
// "reliability"}, each entry {"rate_hz", "p50_us", "p99_us", "max_us", "lost", "sent"}, and for
// bridge, echo and handoffs also "p50_us_all", "p99_us_all". Timings are never asserted anywhere.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_support.hpp"
#include "bridge_test_support.hpp"
#include "mcpc/dds/endpoint.hpp"
#include "mcpc/dds/log.hpp"
#include "mcpc/dds/messages.hpp"
#include "mcpc/rt/clock.hpp"

namespace mcpc::bench {
namespace {

using bridge::testing::ChildProcess;
using dds::JointReference;
using dds::JointStateMessage;
using rt::monotonic_ns;

constexpr std::size_t kJoints = 30;        // config/dds/bridge.yaml's loopback robot
constexpr double kSeqScale = 1e-6;         // joint 0 position = seq * kSeqScale rad
constexpr double kWarmupPosition = -0.01;  // never a measured index; near the start position
constexpr double kWarmupSeconds = 1.0;
// ddsperf_sized: about the mean serialized size of our two messages with 30 joints (a reference
// is about 0.8 kB, a joint state with its 30 names about 1.25 kB, RTPS headers excluded).
constexpr int kSizedPayload = 1024;
// Every series, in the order they run by default; each has a list in the JSON, asked for or not.
constexpr const char* kSeriesList = "bridge,ddsperf,ddsperf_sized,echo,handoffs";

struct Figures {
  double rate_hz = 0.0;
  double p50_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
  std::uint64_t lost = 0;
  std::uint64_t sent = 0;
  double p50_us_all = 0.0;  // bridge, echo, handoffs: over all round trips; 0 for ddsperf
  double p99_us_all = 0.0;
};

nlohmann::json to_json(const Figures& f) {
  nlohmann::json entry = {{"rate_hz", f.rate_hz}, {"p50_us", f.p50_us}, {"p99_us", f.p99_us},
                          {"max_us", f.max_us},   {"lost", f.lost},     {"sent", f.sent}};
  if (f.p50_us_all > 0.0) {
    entry["p50_us_all"] = f.p50_us_all;
    entry["p99_us_all"] = f.p99_us_all;
  }
  return entry;
}

double median(std::vector<double> values) {
  return percentile(values, 0.5);
}

// What the rounds of one series at one rate measured, pooled: the percentiles of every 1 s
// window, and every round trip where the bench timed them itself (bridge, echo, handoffs).
struct Samples {
  std::vector<double> round_trip_us;  // bridge, echo, handoffs
  std::vector<double> return_leg_us;  // bridge, echo: state written -> received
  std::vector<double> p50_per_second, p99_per_second;
  double max_us = 0.0;
  std::uint64_t lost = 0;
  std::uint64_t sent = 0;
};

Figures summarize(Samples samples, double rate_hz) {
  Figures figures;
  figures.rate_hz = rate_hz;
  figures.lost = samples.lost;
  figures.sent = samples.sent;
  figures.max_us = samples.max_us;
  if (!samples.round_trip_us.empty()) {
    figures.p50_us_all = percentile(samples.round_trip_us, 0.5);
    figures.p99_us_all = percentile(samples.round_trip_us, 0.99);
  }
  if (!samples.p50_per_second.empty()) {
    figures.p50_us = median(samples.p50_per_second);
    figures.p99_us = median(samples.p99_per_second);
  } else {  // less than one window answered
    figures.p50_us = figures.p50_us_all;
    figures.p99_us = figures.p99_us_all;
  }
  return figures;
}

std::filesystem::path this_program() {
  return std::filesystem::read_symlink("/proc/self/exe");
}

// The far end of a round trip: the real bridge, or the echo (this program with --echo: a
// ddsperf-pong-style responder that writes a JointState from its listener for every reference,
// with our message types and no servo thread).
enum class Responder : std::uint8_t { bridge, echo };

// How both ends use DDS, the same for every measurement of a run.
struct Setup {
  dds::ReceiveMode receive = dds::ReceiveMode::listener;
  dds::SendMode send = dds::SendMode::direct;
  dds::Reliability reliability = dds::Reliability::reliable;
  std::string far_cpu;      // CPUs of the far ends (bridge, echo, ddsperf pong); empty: --cpu
  int bridge_priority = 0;  // the bridge's realtime_priority (SCHED_FIFO); 0: default scheduler
};

std::string find_program(const std::string& name);

// `arguments` run on `cpus` (taskset, util-linux) when given.
std::vector<std::string> on_cpus(const std::string& cpus, std::vector<std::string> arguments) {
  if (cpus.empty()) return arguments;
  arguments.insert(arguments.begin(), {find_program("taskset"), "-c", cpus});
  return arguments;
}

ChildProcess start_responder(Responder responder, dds_domainid_t domain, const std::string& suffix,
                             const Setup& setup) {
  const std::string reliability(dds::to_string(setup.reliability));
  if (responder == Responder::echo) {
    return ChildProcess(on_cpus(setup.far_cpu, {this_program().string(), "--echo",
                                                std::to_string(domain), suffix, reliability}));
  }
  std::vector<std::string> arguments{(this_program().parent_path() / "mcpc").string(),
                                     "bridge",
                                     "--backend",
                                     "loopback",
                                     "--tick",
                                     "reference",
                                     "--joints",
                                     std::to_string(kJoints),
                                     "--domain",
                                     std::to_string(domain),
                                     "--topic-suffix",
                                     suffix,
                                     "--receive",
                                     dds::to_string(setup.receive),
                                     "--reliability",
                                     reliability,
                                     "--quiet"};
  if (setup.bridge_priority > 0) {
    arguments.push_back("--realtime-priority");
    arguments.push_back(std::to_string(setup.bridge_priority));
  }
  return ChildProcess(on_cpus(setup.far_cpu, arguments));
}

// Adds the round trips of one round (index 1..: 0 = none came back) to `samples`, with the
// percentiles of each 1 s window.
void add_round_trips(const std::vector<std::int64_t>& round_trip_ns, double rate_hz,
                     Samples& samples) {
  std::vector<double> window_us;
  const auto per_window = static_cast<std::size_t>(rate_hz);
  for (std::size_t i = 1; i < round_trip_ns.size(); ++i) {
    ++samples.sent;
    if (round_trip_ns[i] == 0) {
      ++samples.lost;
    } else {
      const double us = static_cast<double>(round_trip_ns[i]) * 1e-3;
      samples.round_trip_us.push_back(us);
      samples.max_us = std::max(samples.max_us, us);
      window_us.push_back(us);
    }
    if (i % per_window == 0 && !window_us.empty()) {
      samples.p50_per_second.push_back(percentile(window_us, 0.5));
      samples.p99_per_second.push_back(percentile(window_us, 0.99));
      window_us.clear();
    }
  }
}

// Adds one round of `seconds` to `samples`.
void round_trips(Responder responder, double rate_hz, double seconds, dds_domainid_t domain,
                 const std::string& suffix, const Setup& setup, Samples& samples) {
  ChildProcess robot = start_responder(responder, domain, suffix, setup);
  const auto count = static_cast<std::size_t>(std::llround(rate_hz * seconds));
  std::vector<std::atomic<std::int64_t>> sent_ns(count + 1);
  std::vector<std::atomic<std::int64_t>> round_trip_ns(count + 1);
  // Return leg: the bridge's dds_write of the state (its source timestamp, system clock, same
  // machine) to this process's receive thread.
  std::vector<std::atomic<std::int64_t>> return_leg_ns(count + 1);

  dds::Participant controller(domain);
  dds::JointReference reference;
  reference.resize_joints(kJoints);
  dds::Publisher<dds::JointReference> references(controller, dds::topics::joint_reference(suffix),
                                                 setup.reliability, reference, setup.send);
  dds::JointStateMessage state_prototype;
  state_prototype.resize_joints(kJoints);
  // Runs on the receive thread as each state arrives: that is where the round trip ends.
  dds::Subscriber<dds::JointStateMessage> states(
      controller, dds::topics::joint_states(suffix), setup.reliability, state_prototype,
      [&](const dds::JointStateMessage& state, const dds::SampleMeta& meta) {
        const std::int64_t now = rt::monotonic_ns();
        const std::int64_t now_system = rt::system_ns();
        if (state.position_rad.empty()) return false;
        const long long seq = std::llround(state.position_rad[0] / kSeqScale);
        if (seq < 1 || static_cast<std::size_t>(seq) > count) return false;
        const auto index = static_cast<std::size_t>(seq);
        const std::int64_t sent = sent_ns[index].load(std::memory_order_acquire);
        if (sent != 0 && round_trip_ns[index].load(std::memory_order_relaxed) == 0) {
          round_trip_ns[index].store(now - sent, std::memory_order_relaxed);
          return_leg_ns[index].store(now_system - meta.source_timestamp_ns,
                                     std::memory_order_relaxed);
        }
        return false;
      },
      setup.receive);
  if (!references.wait_for_matched(1, 30.0) || !states.wait_for_matched(1, 30.0)) {
    throw std::runtime_error("the bridge process did not match within 30 s");
  }

  const auto period_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  std::int64_t next = rt::monotonic_ns();
  // The sequence number on the wire increases across warm-up and measurement; joint 0 carries
  // the measurement index (0: warm-up, not measured).
  std::uint64_t wire_seq = 0;
  const auto send_reference = [&](std::size_t index) {
    reference.seq = ++wire_seq;
    reference.stamp_ns = rt::system_ns();
    reference.position_rad[0] =
        index == 0 ? kWarmupPosition : static_cast<double>(index) * kSeqScale;
    if (index != 0) sent_ns[index].store(rt::monotonic_ns(), std::memory_order_release);
    references.publish(reference);
    // After a stall of this thread the next reference goes out one period after this one rather
    // than in a catch-up burst, which the writer's slot would collapse to its newest reference.
    next = std::max(next + period_ns, rt::monotonic_ns() + period_ns / 2);
    rt::sleep_until_ns(next);
  };
  // Warm-up: both sides matched, caches and threads hot; not measured.
  const auto warmup = static_cast<std::size_t>(rate_hz * kWarmupSeconds);
  for (std::size_t i = 0; i < warmup; ++i) send_reference(0);
  for (std::size_t index = 1; index <= count; ++index) send_reference(index);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto [robot_exit, robot_output] = robot.stop();
  const char* name = responder == Responder::bridge ? "bridge " : "echo   ";
  // Where the lost ones went, from the bridge's own final status.
  if (responder == Responder::bridge) try {
      const auto status = nlohmann::json::parse(robot_output);
      std::fprintf(stderr,
                   "bridge  %6.0f Hz  bridge: %llu references received, %llu sequence gaps, %llu "
                   "superseded before the servo tick took them\n",
                   rate_hz, status["references_received"].get<unsigned long long>(),
                   status["sequence_gaps"].get<unsigned long long>(),
                   status["references_superseded"].get<unsigned long long>());
      const auto& latency = status["latency_us"];
      std::fprintf(stderr,
                   "bridge  %6.0f Hz  inside the bridge, p50/p99 us: reference -> tick %.1f/%.1f, "
                   "tick -> state %.1f/%.1f, state hand-over %.1f/%.1f\n",
                   rate_hz, latency["reference_to_tick"]["p50"].get<double>(),
                   latency["reference_to_tick"]["p99"].get<double>(),
                   latency["tick_to_state"]["p50"].get<double>(),
                   latency["tick_to_state"]["p99"].get<double>(),
                   latency["state_handover"]["p50"].get<double>(),
                   latency["state_handover"]["p99"].get<double>());
    } catch (const nlohmann::json::exception&) {
      std::fprintf(stderr, "bench dds: the bridge exited with %d without its status\n", robot_exit);
    }
  std::fprintf(stderr,
               "%s %6.0f Hz  controller writer: %llu written, %llu superseded in its slot\n", name,
               rate_hz, static_cast<unsigned long long>(references.written()),
               static_cast<unsigned long long>(references.superseded()));

  std::vector<std::int64_t> measured_ns(count + 1);
  for (std::size_t i = 1; i <= count; ++i) {
    measured_ns[i] = round_trip_ns[i].load();
    if (measured_ns[i] != 0)
      samples.return_leg_us.push_back(static_cast<double>(return_leg_ns[i].load()) * 1e-3);
  }
  add_round_trips(measured_ns, rate_hz, samples);
}

// handoffs: see the top of this file. Its two threads run on `cpus` (empty: where this process
// runs, --cpu). Adds one round of `seconds` to `samples`.
void handoff_round_trips(double rate_hz, double seconds, const std::string& cpus,
                         Samples& samples) {
  const std::vector<int> cpu_list = cpus.empty() ? std::vector<int>{} : rt::parse_cpu_list(cpus);
  const auto count = static_cast<std::size_t>(std::llround(rate_hz * seconds));
  const auto period_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  rt::EventCounter ping;
  rt::EventCounter pong;
  std::atomic<bool> done{false};
  std::vector<std::int64_t> round_trip_ns(count + 1);
  // The far thread waits as the bridge's state sender does (a deadline 100 ms ahead) and answers.
  std::thread far([&] {
    rt::set_cpu_affinity(cpu_list);
    std::uint32_t seen = ping.value();
    while (!done.load(std::memory_order_acquire)) {
      const std::uint32_t now = ping.wait_until(seen, rt::monotonic_ns() + 100'000'000);
      if (now != seen) pong.notify();
      seen = now;
    }
  });
  std::thread near([&] {
    rt::set_cpu_affinity(cpu_list);
    std::int64_t next = rt::monotonic_ns() + period_ns;
    const auto warmup = static_cast<std::size_t>(rate_hz * kWarmupSeconds);
    for (std::size_t i = 0; i < warmup + count; ++i) {
      rt::sleep_until_ns(next);
      next = std::max(next + period_ns, rt::monotonic_ns() + period_ns / 2);
      const std::uint32_t seen = pong.value();
      const std::int64_t start = rt::monotonic_ns();
      ping.notify();
      if (pong.wait_until(seen, start + 1'000'000'000) != seen && i >= warmup)
        round_trip_ns[i - warmup + 1] = rt::monotonic_ns() - start;
    }
  });
  near.join();
  done.store(true, std::memory_order_release);
  ping.notify();
  far.join();
  add_round_trips(round_trip_ns, rate_hz, samples);
}

std::atomic<bool> echo_stop{false};

// --echo DOMAIN SUFFIX: answers every reference with a JointState (joint 0 = the reference's
// joint 0) written directly from the reference listener, until SIGTERM.
int run_echo(dds_domainid_t domain, const std::string& suffix, dds::Reliability reliability) {
  std::signal(SIGTERM, [](int) { echo_stop.store(true); });
  dds::Participant participant(domain);
  dds::JointStateMessage state;
  state.resize_joints(kJoints);
  for (std::size_t j = 0; j < kJoints; ++j) state.name[j] = "JOINT" + std::to_string(j);
  state.frame_id = "base_link";
  dds::Publisher<dds::JointStateMessage> states(participant, dds::topics::joint_states(suffix),
                                                reliability, state, dds::SendMode::direct);
  dds::JointReference prototype;
  prototype.resize_joints(kJoints);
  dds::Subscriber<dds::JointReference> references(
      participant, dds::topics::joint_reference(suffix), reliability, prototype,
      [&](const dds::JointReference& reference, const dds::SampleMeta&) {
        state.stamp_ns = rt::system_ns();
        std::copy(reference.position_rad.begin(), reference.position_rad.end(),
                  state.position_rad.begin());
        states.publish(state);
        return false;
      },
      dds::ReceiveMode::listener);
  while (!echo_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return 0;
}

std::string find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream folders(path != nullptr ? path : "/usr/bin");
  std::string folder;
  while (std::getline(folders, folder, ':')) {
    const auto candidate = std::filesystem::path(folder) / name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  throw std::runtime_error(name + " not found on PATH (Debian package cyclonedds-tools)");
}

// `payload_bytes` 0: ddsperf's minimal KS sample; otherwise its octet sequence has that size.
// Adds one round of `seconds` to `samples`.
void ddsperf_round_trips(const std::string& ddsperf, double rate_hz, double seconds,
                         dds_domainid_t domain, int payload_bytes, dds::Reliability reliability,
                         const std::string& far_cpu, Samples& samples) {
  const bool best_effort = reliability == dds::Reliability::best_effort;
  const std::string duration = std::to_string(static_cast<int>(std::ceil(seconds)));
  std::vector<std::string> pong_arguments{
      ddsperf, "-i", std::to_string(domain), "-D",
      std::to_string(static_cast<int>(std::ceil(seconds)) + 30)};
  if (best_effort) pong_arguments.push_back("-u");
  pong_arguments.push_back("pong");
  bridge::testing::ChildProcess pong(on_cpus(far_cpu, pong_arguments));
  std::vector<std::string> ping_arguments{ddsperf,  "-i",           std::to_string(domain), "-D",
                                          duration, "-Qminmatch:1", "-Qinitwait:20"};
  if (best_effort) ping_arguments.push_back("-u");
  for (const std::string& word :
       {std::string("ping"), std::to_string(static_cast<int>(rate_hz)) + "Hz"}) {
    ping_arguments.push_back(word);
  }
  if (payload_bytes > 0) {
    ping_arguments.push_back("size");
    ping_arguments.push_back(std::to_string(payload_bytes));
  }
  bridge::testing::ChildProcess ping(ping_arguments);
  const auto [code, output] = ping.finish();
  static_cast<void>(pong.stop());
  if (code != 0) std::cerr << "bench dds: ddsperf ping exited with " << code << "\n";

  // "... size 12 mean 27.778us min 13.089us 50% 19.717us 90% 36.784us 99% 69.015us
  //  max 720.614us cnt 999" once per second; "ping timed out (total N times)".
  const std::regex line(R"(50% ([0-9.]+)us .*99% ([0-9.]+)us max ([0-9.]+)us cnt ([0-9]+))");
  const std::regex timeouts(R"(timed out \(total ([0-9]+) times\))");
  // ddsperf's figures are half round trips (see the top of this file).
  constexpr double kRoundTrip = 2.0;
  std::uint64_t received = 0;
  std::uint64_t lost = 0;
  bool any = false;
  std::istringstream lines(output);
  for (std::string text; std::getline(lines, text);) {
    std::smatch match;
    if (std::regex_search(text, match, line)) {
      any = true;
      samples.p50_per_second.push_back(kRoundTrip * std::stod(match[1].str()));
      samples.p99_per_second.push_back(kRoundTrip * std::stod(match[2].str()));
      samples.max_us = std::max(samples.max_us, kRoundTrip * std::stod(match[3].str()));
      received += std::stoull(match[4].str());
    } else if (std::regex_search(text, match, timeouts)) {
      lost = std::stoull(match[1].str());
    }
  }
  if (!any) std::cerr << "bench dds: no ddsperf statistics in its output:\n" << output;
  samples.lost += lost;
  samples.sent += received + lost;
}

int run(int argc, char** argv) {
  if (argc == 5 && std::string(argv[1]) == "--echo") {
    return run_echo(static_cast<dds_domainid_t>(std::stoi(argv[2])), argv[3],
                    dds::parse_reliability(argv[4]));
  }
  CLI::App cli(
      "Reference -> bridge -> state round trips beside ddsperf, an echo with our message "
      "types and two bare thread hand-offs (docs/bridge.md).",
      "mcpc bench dds");
  bool json_only = false;
  double seconds = 30.0;
  int rounds = 6;
  std::vector<double> rates = {200.0, 1000.0};
  std::string ddsperf, receive_text = "listener", reliability_text = "reliable", cpu_text;
  std::string send_text = "direct";
  const std::vector<std::string> known = split_list(kSeriesList);
  std::vector<std::string> series = known;
  Setup setup;
  cli.add_flag("--json", json_only, "print only the JSON summary");
  cli.add_option("--seconds", seconds, "seconds per rate and series, over all rounds")
      ->check(mcpc::cli::positive)
      ->capture_default_str();
  cli.add_option("--rounds", rounds, "rounds the series take in turn")
      ->check(mcpc::cli::positive)
      ->capture_default_str();
  cli.add_option("--rates", rates, "reference rates in Hz, comma-separated")
      ->delimiter(',')
      ->check(mcpc::cli::positive)
      ->capture_default_str();
  cli.add_option("--ddsperf", ddsperf, "the ddsperf program (default: found on PATH)");
  cli.add_option("--receive", receive_text, "how the bridge takes references")
      ->check(CLI::IsMember({"listener", "waitset"}))
      ->capture_default_str();
  cli.add_option("--reliability", reliability_text, "QoS of every topic")
      ->check(CLI::IsMember({"reliable", "best_effort"}))
      ->capture_default_str();
  cli.add_option("--cpu", cpu_text, "CPUs of every process (e.g. 0 or 0-3,6)");
  cli.add_option("--far-cpu", setup.far_cpu, "CPUs of the far ends (default: as --cpu)");
  cli.add_option("--bridge-priority", setup.bridge_priority,
                 "SCHED_FIFO priority of the bridge's servo thread (0: default scheduler)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  cli.add_option("--send", send_text, "how the controller writes its references")
      ->check(CLI::IsMember({"direct", "decoupled"}))
      ->capture_default_str();
  cli.add_option("--series", series, "the series to measure, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember(known))
      ->capture_default_str();
  if (const auto done = parse_command_line(cli, argc, argv, false)) return *done;
  if (!setup.far_cpu.empty()) static_cast<void>(rt::parse_cpu_list(setup.far_cpu));
  setup.receive = dds::parse_receive_mode(receive_text);
  setup.reliability = dds::parse_reliability(reliability_text);
  setup.send = send_text == "direct" ? dds::SendMode::direct : dds::SendMode::decoupled;
  if (seconds / rounds < 2.0)
    throw std::invalid_argument("--seconds / --rounds must be at least 2 s (ddsperf's windows)");
  // Pins this process before any thread exists; the bridge, the echo and ddsperf inherit it.
  if (!cpu_text.empty()) rt::set_cpu_affinity(rt::parse_cpu_list(cpu_text));
  bridge::testing::use_loopback_profile();
  dds::set_log_enabled(false);
  const std::string ddsperf_path = ddsperf.empty() ? find_program("ddsperf") : ddsperf;

  nlohmann::json result = {{"cpu", cpu_text.empty() ? "all" : cpu_text},
                           {"far_cpu", setup.far_cpu.empty() ? "as cpu" : setup.far_cpu},
                           {"bridge_priority", setup.bridge_priority},
                           {"rounds", rounds},
                           {"controller_send", send_text},
                           {"reliability", std::string(dds::to_string(setup.reliability))}};
  for (const std::string& name : known) result[name] = nlohmann::json::array();  // even unasked
  int offset = 0;
  for (const double rate : rates) {
    // Round-robin: every series runs `rounds` times for seconds / rounds, in turn, so that the
    // host's slow swings in speed fall on all of them alike.
    std::vector<Samples> pooled(series.size());
    for (int round = 0; round < rounds; ++round) {
      for (std::size_t k = 0; k < series.size(); ++k) {
        const std::string& name = series[k];
        const dds_domainid_t domain = bridge::testing::unique_domain(offset++);
        if (name == "bridge" || name == "echo") {
          round_trips(name == "bridge" ? Responder::bridge : Responder::echo, rate,
                      seconds / rounds, domain,
                      bridge::testing::unique_suffix(name + std::to_string(offset)), setup,
                      pooled[k]);
        } else if (name == "handoffs") {
          handoff_round_trips(rate, seconds / rounds, setup.far_cpu, pooled[k]);
        } else {
          ddsperf_round_trips(ddsperf_path, rate, seconds / rounds, domain,
                              name == "ddsperf" ? 0 : kSizedPayload, setup.reliability,
                              setup.far_cpu, pooled[k]);
        }
      }
    }
    std::vector<std::pair<std::string, Figures>> measured;
    for (std::size_t k = 0; k < series.size(); ++k) {
      const bool has_legs = !pooled[k].return_leg_us.empty();
      const double return_p50 = has_legs ? percentile(pooled[k].return_leg_us, 0.5) : 0.0;
      const Figures figures = summarize(std::move(pooled[k]), rate);
      if (!json_only && has_legs) {
        std::fprintf(stderr,
                     "%-13s %6.0f Hz  legs: reference -> state written p50 %.1f us, state "
                     "written -> received p50 %.1f us\n",
                     series[k].c_str(), rate, figures.p50_us_all - return_p50, return_p50);
      }
      result[series[k]].push_back(to_json(figures));
      measured.emplace_back(series[k], figures);
    }
    if (json_only) continue;
    const auto find = [&](const std::string& wanted) -> const Figures* {
      for (const auto& [name, f] : measured) {
        if (name == wanted) return &f;
      }
      return nullptr;
    };
    const Figures* reference = find("ddsperf");
    const bool compare = reference != nullptr && reference->p50_us > 0.0 && reference->p99_us > 0.0;
    for (const auto& [name, f] : measured) {
      std::fprintf(stderr,
                   "%-13s %6.0f Hz  1 s windows: p50 %8.1f us  p99 %8.1f us  max %8.1f us  "
                   "lost %llu/%llu",
                   name.c_str(), f.rate_hz, f.p50_us, f.p99_us, f.max_us,
                   static_cast<unsigned long long>(f.lost),
                   static_cast<unsigned long long>(f.sent));
      // The hand-offs are no round trip through DDS: a ratio to ddsperf would mean nothing.
      const bool ratio = compare && name != "ddsperf" && name != "handoffs";
      if (ratio) {
        std::fprintf(stderr, "  %.2fx / %.2fx ddsperf", f.p50_us / reference->p50_us,
                     f.p99_us / reference->p99_us);
      }
      if (f.p50_us_all > 0.0) {
        std::fprintf(stderr, "\n%-13s %6.0f Hz  all round trips: p50 %5.1f us  p99 %8.1f us",
                     name.c_str(), f.rate_hz, f.p50_us_all, f.p99_us_all);
        if (ratio) {
          std::fprintf(stderr, "  %.2fx / %.2fx ddsperf's windows",
                       f.p50_us_all / reference->p50_us, f.p99_us_all / reference->p99_us);
        }
      }
      std::fprintf(stderr, "\n");
    }
    const Figures* bridge_figures = find("bridge");
    const Figures* echo_figures = find("echo");
    const Figures* handoff_figures = find("handoffs");
    if (bridge_figures != nullptr && echo_figures != nullptr && handoff_figures != nullptr) {
      std::fprintf(
          stderr, "%-13s %6.0f Hz  bridge - echo: p50 %.1f us; two bare hand-offs: p50 %.1f us\n",
          "floor", rate, bridge_figures->p50_us - echo_figures->p50_us, handoff_figures->p50_us);
    }
  }
  std::cout << result.dump() << std::endl;
  return 0;
}

}  // namespace
}  // namespace mcpc::bench

int main(int argc, char** argv) {
  try {
    return mcpc::bench::run(argc, argv);
  } catch (const std::exception& error) {
    std::cerr << "mcpc bench dds: " << error.what() << "\n";
    return 1;
  }
}
