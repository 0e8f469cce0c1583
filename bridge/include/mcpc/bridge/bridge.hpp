// The robot-side bridge: DDS joint references in, a hardware::HardwareInterface (its safety
// rules included) driven at the servo period, joint states and the bridge's status out.
//
// Threads: the servo loop runs on the thread that calls run(); a receive thread (Subscriber)
// validates references and hands the newest over; sender threads (Publisher) write states and
// status; a status thread publishes the status every status_period_s and logs the servo loop's
// events. The servo loop only touches LatestSlots, atomics and an event ring: it never waits on
// DDS, takes no lock and allocates nothing after set-up.
//
// Reference watchdog, counted in servo periods and seconds since the last fresh reference:
//   streaming --(hold_after_missed_periods periods without one)--> holding: last reference's
//     position, zero velocity and feed-forward;
//   holding --(stop_after_s without one)--> stopped: hardware.request_stop(), no more writes;
//   holding or stopped --(a fresh valid reference)--> streaming (after a stop: clear the alarm
//     and servo on again, provided the reference is within resume_max_position_error_rad of the
//     measured position; otherwise it stays stopped and says why).
// Before the first reference the bridge is `waiting` and holds the measured start position; the
// first reference, like the one after a stop, must be within resume_max_position_error_rad.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mcpc/dds/endpoint.hpp"
#include "mcpc/dds/entities.hpp"
#include "mcpc/dds/messages.hpp"
#include "mcpc/hardware/estimation/base_estimator.hpp"
#include "mcpc/hardware/hardware_interface.hpp"
#include "mcpc/rt/latency_histogram.hpp"

namespace mcpc::bridge {

// What drives the servo tick. `period` is the robot's: backend.wait_for_period(). `reference`
// ticks as soon as a reference arrives; without one, half a period after it was due and then
// every period (so the watchdog holds 0.5 periods later than with `period`); it exists so that the
// benchmark can time the full reference -> hardware -> state path without the wait for the next
// period in the middle. Never use it with real hardware.
enum class TickSource : std::uint8_t { period, reference };

// What rt/mcpc/base_state carries. `estimate` (the default): the base estimator's output from the
// backend's encoders, IMU and force sensors; when the backend has no sensors or no robot
// description is given, the bridge says so in its log and publishes the backend's truth instead
// (the loopback stand-in). `truth`: the backend's ground truth (tests, comparisons). Whatever the
// choice, a backend that has a ground truth also publishes it on rt/mcpc/base_truth.
enum class BaseSource : std::uint8_t { estimate, truth };
BaseSource parse_base_source(const std::string& text);  // "estimate" | "truth"; throws

// A push on the simulated robot's base: a horizontal force of `force_n` newtons along
// `direction` (a unit vector in the world's x-y plane) for `duration_s`, starting when the
// motion's own time reaches `at_s` (docs/bridge.md, "The motion's own time").
struct Push {
  double force_n = 0.0;
  double at_s = 0.0;
  std::array<double, 2> direction{1.0, 0.0};
  double duration_s = 0.1;
};
// "N@T[:+x|-x|+y|-y]" (N > 0 newtons, T >= 0 seconds; +x, forward, by default). Throws
// std::invalid_argument naming what is wrong.
Push parse_push(const std::string& text);

struct BridgeConfig {
  dds_domainid_t domain_id = DDS_DOMAIN_DEFAULT;
  std::string topic_suffix;  // appended to every topic name (tests)
  dds::Reliability reliability = dds::Reliability::reliable;
  int hold_after_missed_periods = 3;
  double stop_after_s = 0.5;
  // The robot starts or restarts only on a reference this close to its measured position: about one
  // period of motion at the velocity limit, which the hardware wrapper's step check also allows.
  double resume_max_position_error_rad = 0.05;
  double status_period_s = 0.1;
  // Every joint's gains for a backend whose configuration has none (the loopback stand-in);
  // `mcpc bridge` gives them to HardwareInterface::set_gains. Bridge itself ignores them.
  hardware::PdGains gains{1000.0, 10.0};
  std::string frame_id = "base_link";  // of the published joint states
  TickSource tick = TickSource::period;
  // How references are taken (endpoint.hpp). `listener` by default: it takes each reference on
  // the delivering thread; the waitset thread's reader keeps the last 8 and can lose references
  // when its thread is not scheduled in time (docs/bridge.md has the measurements).
  dds::ReceiveMode receive = dds::ReceiveMode::listener;
  // SCHED_FIFO priority of the servo thread (the receive thread gets one less, the sender
  // threads two less); 0 keeps the default scheduler. Refusal by the system is logged, not fatal.
  int realtime_priority = 0;
  // CPUs the whole bridge process runs on (empty: all). `mcpc bridge` applies it before any
  // thread exists, so Cyclone's threads inherit it; one CPU keeps every hand-over of the
  // reference -> state path on a CPU that is already awake (docs/bridge.md).
  std::vector<int> cpu_affinity;
  // CPU the servo thread is pinned to when run() starts (-1: not pinned). `mcpc bridge` takes it
  // from the hardware backend's servo map (servo_cpu in config/hardware/hrp2.yaml).
  int servo_cpu = -1;
  // Process settings that `mcpc bridge` uses and Bridge ignores (paths resolved against the
  // configuration file's folder): the Cyclone DDS profile used when CYCLONEDDS_URI is unset,
  // and the hardware backend's own configuration file.
  std::string dds_profile;
  std::string hardware_config;
  // The base state (see BaseSource), the robot description the estimator's kinematics come from
  // (config/robots/hrp2/hrp2.yaml; `mcpc bridge` takes the backend's), and its settings.
  BaseSource base_source = BaseSource::estimate;
  std::string robot_yaml;
  hardware::EstimatorConfig estimator;
  // The scenario's contact bodies (hardware::World::contacts, in order), for the contact-wrench
  // names the estimator does not know and for logging the active-contact mask. May be empty.
  std::vector<std::string> scenario_contacts;
};

// Reads a bridge configuration (YAML, see config/dds/README.md) into `config`, keeping the
// values of `config` for keys that are absent. Throws std::runtime_error naming the file and key.
void load_bridge_config(const std::string& path, BridgeConfig& config);
TickSource parse_tick_source(const std::string& text);  // "period" | "reference"; throws

class Bridge {
 public:
  // Creates the DDS entities and the threads around the servo loop; `hardware` must be configured
  // (inactive, gains set) and outlive the bridge. Throws on DDS or configuration errors.
  Bridge(hardware::HardwareInterface& hardware, BridgeConfig config);
  ~Bridge();
  Bridge(const Bridge&) = delete;
  Bridge& operator=(const Bridge&) = delete;

  // Waits for the first measured state, turns the servos on (activate(): the gain ramp) and runs
  // the servo loop on the calling thread until `stop` becomes true or `duration_s` (> 0) has
  // passed. Leaves the robot in a controlled stop.
  void run(const std::atomic<bool>& stop, double duration_s = 0.0);

  // A snapshot of the counters (any thread).
  dds::BridgeStatusMessage status() const;

  // Pushes to apply to the backend's base (HardwareBackend::push_base) at the motion's own
  // times; call before run() (not thread-safe against a running loop). Throws
  // std::invalid_argument on a bad push; a backend that cannot be pushed logs it at the time.
  void schedule_push(const Push& push);

  // Whether rt/mcpc/base_state carries the estimate (false: the backend's truth, see BaseSource).
  bool publishes_estimate() const;

  // Where a reference's time goes inside the bridge, so far: from its acceptance on the receive
  // thread to the servo tick that takes it (with tick: period, the wait for the tick), from the
  // tick's start to its state being published, and from that publish to the state sender's
  // dds_write. Any thread may call it.
  struct Latency {
    rt::LatencyHistogram::Summary reference_to_tick;
    rt::LatencyHistogram::Summary tick_to_state;
    rt::LatencyHistogram::Summary state_handover;
  };
  Latency latency() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mcpc::bridge
