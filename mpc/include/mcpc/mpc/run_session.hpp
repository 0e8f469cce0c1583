// A run: a plan streamed through the reference sampler to a running bridge over DDS
// (bridge::BridgeClient), and what the robot did, measured only from what the bridge publishes:
// joint states, the base state (rt/mcpc/base_state: the robot's estimate once the bridge has an
// estimator), the truth beside it where the mock publishes one (rt/mcpc/base_truth), and the
// bridge's status (its counters of applied references). `mcpc run` drives it, with the bridge
// in this process or in its own.
//
// Sequence: the bridge brings its robot up by itself (servo-on gain ramp, crane lowered); the
// session takes states for `settle_s`, then the sampler streams from the settled, measured
// posture: the blend to the plan's first sample, the plan (motion time 0 .. T), `hold_s` of its
// last sample. Each cycle the sampler's port (on the sampler's thread) publishes the reference,
// takes the newest states and records one row into a buffer allocated beforehand.
//
// Definitions (docs/run.md):
//   stream_gaps: servo periods of the stream in which the bridge applied no fresh reference:
//     the sampler's periods from its first cycle to its last (cycles + skipped periods) minus
//     the references the bridge applied (BridgeStatus_.references_applied). A reference lost,
//     rejected, or superseded in the bridge's slot by the next one, and a period in which the
//     sampler published nothing, each leave one servo period without a fresh reference.
//   tracking error: |measured q − commanded q of the previous cycle| (what the newest state
//     answers to), worst joint, over the plan and the hold.
//   contact sensed: the measured normal force (world z) of a contact above sensed_force_n.
//   contact mismatch: planned load ≥ planned_force_n but not sensed, or sensed while the plan has
//     the contact free; an episode counts once it has lasted mismatch_periods.
//   contact slip: horizontal motion of a contact point while planned and sensed, from where it
//     touched down (the truth's contact positions when published, else the base state's).
//   base estimate error: |estimated − true base position| while both are published.
//   fell: the base (true when published, else estimated) below fall_height_m or tilted more than
//     fall_tilt_rad.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mcpc/bridge/bridge_client.hpp"
#include "mcpc/mpc/reference_sampler.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/state.hpp"

namespace mcpc::mpc {

// When the state a replan starts from was taken (CLOCK_MONOTONIC, ns): `arrival_ns` when the
// sampler's port took it from the bridge client (its arrival at the controller, at most one
// sampler period after DDS delivered it), `measured_ns` the robot side's stamp of the base state
// it carries (the measurement's time; 0 without a base state).
struct StateTiming {
  std::int64_t arrival_ns = 0;
  std::int64_t measured_ns = 0;
};

struct RunOptions {
  double servo_rate_hz = 200.0;
  double settle_s = 8.0;  // hold while the bridge's robot comes up
  double blend_s = 2.0;
  // The sampler's fade of the offset at a plan switch (SamplerConfig::switch_blend_s; 0: exact).
  double switch_blend_s = 0.0;
  double hold_s = 1.0;
  int realtime_priority = 0;  // the sampler's SCHED_FIFO priority (0: default scheduler)
  double fall_height_m = 0.35;
  double fall_tilt_rad = 0.6;
  double sensed_force_n = 10.0;
  double planned_force_n = 50.0;
  int mismatch_periods = 10;
  // Called about every progress_period_s from the calling thread while the plan streams.
  double progress_period_s = 0.5;
  std::function<void(const std::string& line)> progress;
  // Closed loop (`mcpc run --controller preview`): called on the session's thread about every
  // replan_period_s while the plan streams (from motion time 0), with the newest measured state
  // (motion time = scenario time; joints in the model's order from the bridge's joint states,
  // the base from its base state) and the sampler, to which it hands the plans it accepts. It
  // returns the motion time at which the newest plan it handed over ends (≤ 0: none yet): the
  // session then streams until that end and the hold. Empty: open loop (the plan as given).
  std::function<double(const planner::State& measured, ReferenceSampler& sampler,
                       const StateTiming& timing)>
      replan;
  double replan_period_s = 0.1;
};

struct RunResult {
  bool completed = false;  // the whole plan and the hold were streamed
  bool fell = false;       // meaningful only with a base state (or the truth)
  std::string fall_reason;
  bool base_state_seen = false;  // the bridge published rt/mcpc/base_state
  std::uint64_t stream_gaps = 0;
  std::uint64_t sampler_skipped_periods = 0;
  std::uint64_t sampler_cycles = 0;
  std::uint64_t deadline_misses = 0;  // the sampler's wake-ups after the following deadline
  std::uint64_t references_applied = 0;
  bool bridge_status_seen = false;
  dds::BridgeStatusMessage bridge_status;  // the last one received
  double max_tracking_error_rad = 0.0;
  std::string max_tracking_joint;
  double max_contact_slip_m = 0.0;
  std::optional<double> max_base_estimate_error_m;  // empty: no truth published
  std::string base_truth_note;                      // why it is empty
  std::uint64_t contact_mismatches = 0;
  std::uint64_t contact_mismatch_periods = 0;
  // Contact bodies of the scenario the bridge's base state has no wrench for (not judged).
  std::vector<std::string> unmeasured_contacts;
  double motion_duration_s = 0.0;
  bool sampler_realtime = false;
  rt::LatencyHistogram::Summary cycle_time;
  // The plan executing when the stream ended (1: the offline plan) and the sampler's switches.
  std::uint64_t final_plan_id = 0;
  std::uint64_t plan_switches = 0;
  std::uint64_t faded_switches = 0;        // switches whose offset the sampler faded
  double largest_switch_offset_rad = 0.0;  // the largest joint offset one of them carried
  // Per plan id (index; ids ≥ its size are not recorded): when the first reference sampled from
  // it was handed to the bridge client (CLOCK_MONOTONIC, ns; 0: never sent). The closed loop's
  // latency is this minus its state's StateTiming.
  std::vector<std::int64_t> plan_first_sent_ns;
  std::vector<std::string> joint_names;
  std::vector<std::string> columns;  // run.csv
  std::vector<double> rows;          // row-major, columns.size() wide
  std::size_t row_count = 0;

  nlohmann::json summary() const;  // run.json's measured fields
};

// Streams `plan` (checked against `scenario`) through `client`, which must be connect()ed. Without
// a base state from the bridge (a backend that has none) the run streams all the same and reports
// what depends on the base (fall, slip, contact forces) as not measured. Throws std::runtime_error
// when the plan does not fit the bridge's joints.
RunResult run_plan(bridge::BridgeClient& client, const planner::Plan& plan,
                   const planner::Scenario& scenario, const RunOptions& options);

// Writes run.csv (header `columns`, one line per row, shortest exact numbers).
void write_run_csv(const std::string& path, const RunResult& result);

}  // namespace mcpc::mpc
