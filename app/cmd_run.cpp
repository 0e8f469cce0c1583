// `mcpc run SCENARIO.yaml --backend mock|hrp2-sim -o DIR [--inproc] [--controller off]
// [--plan PLAN.json] [--push N@T[:+x|-x|+y|-y]]`: plans the scenario (or takes a plan), then
// streams it through the reference sampler (mcpc_mpc) to a bridge over DDS, the bridge in its own
// process (`mcpc bridge`, started and stopped here) or with --inproc in this one; writes run.json,
// run.csv, run.png and report.html in DIR. The session is mpc::run_plan; this file parses, starts
// the bridge and writes.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "command.hpp"
#include "fault_injection.hpp"
#include "mcpc/bridge/bridge.hpp"
#include "mcpc/bridge/bridge_client.hpp"
#include "mcpc/hardware/backends.hpp"
#include "mcpc/mpc/preview_controller.hpp"
#include "mcpc/mpc/run_session.hpp"
#include "mcpc/mpc/solution_file.hpp"
#include "mcpc/mpc/status_publisher.hpp"
#include "mcpc/planner/ipopt_solver.hpp"
#include "mcpc/planner/plan.hpp"
#include "mcpc/planner/plan_outputs.hpp"
#include "mcpc/planner/scenario.hpp"
#include "mcpc/planner/verify.hpp"
#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/thread.hpp"
#include "scenario_world.hpp"
#if defined(MCPC_HARDWARE_HAS_MOCK)
#include "mcpc/hardware/mock/mujoco_robot.hpp"
#endif
#if defined(MCPC_HAVE_VIEWER)
#include "mcpc/viewer/page.hpp"
#endif

extern char** environ;

namespace mcpc::app {
namespace {

namespace fs = std::filesystem;

struct RunArguments {
  std::string scenario;
  std::string plan;
  std::string backend = "mock";
  std::string out = "run_out";
  std::string controller = "off";
  std::string push;
  std::string mock_config = std::string(MCPC_CONFIG_DIR) + "/hardware/mock.yaml";
  std::string bridge_config = std::string(MCPC_CONFIG_DIR) + "/dds/bridge.yaml";
  bool inproc = false;
  bool no_plots = false;
  bool quiet = false;
  int domain = -1;
  std::string topic_suffix;
  std::string reliability;  // empty: the bridge configuration's
  double settle_s = 8.0;
  double hold_s = 1.0;
  int realtime_priority = 80;
  int threads = 0;
  // The closed loop (--controller preview): docs/controller.md.
  double replan_period_s = 0.1;
  double lookahead_s = 0.5;
  double replan_deadline_s = 0.4;
  double footstep_region_m = 0.0;
  double joint_error_gain = 1.0;  // preview: the issue's prediction (with the switch blend)
  double switch_blend_s = 0.1;    // preview: the sampler's fade of the offset at a window switch
  std::string window_solver = "ipopt";  // preview: the warm windows' solver
  std::string windows_dir;              // debug: every accepted window's plan.json, verified
  std::string inject_fault;             // test hook: FaultInjection
  std::string solution;  // with --plan: the plan's primal-dual solution (solution.json)
};

// The offline solve's primal-dual solution, which the preview controller's first window is
// shifted from: written beside plan.json as solution.json (mpc/solution_file.hpp), read back with
// --solution so that a closed loop can run from a plan planned before (without it the first
// window starts cold).
planner::WarmStart read_solution(const std::string& path) {
  try {
    return mpc::read_solution_file(path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("--solution ") + e.what());
  }
}

// N@T[:+x|-x|+y|-y]: N newtons for 0.1 s at motion time T, +x (forward) by default.
void check_push(const std::string& push) {
  static const std::regex form(R"(^([0-9]+(\.[0-9]*)?)@([0-9]+(\.[0-9]*)?)(:([+-][xy]))?$)");
  if (!std::regex_match(push, form)) {
    throw std::invalid_argument("--push " + push +
                                ": expected N@T[:+x|-x|+y|-y] (newtons, motion time in s), e.g. "
                                "150@1.2:-y");
  }
}

// The bridge in its own process: `mcpc bridge` (this executable) on the same backend and topics;
// its final status line goes to DIR/bridge.json, its log to DIR/bridge.log.
class BridgeProcess {
 public:
  BridgeProcess(const RunArguments& a, const std::string& suffix, const fs::path& out,
                const std::string& scenario_file) {
    // This program; " (deleted)" when its file was replaced since it started (a rebuild): the
    // new file at the same path is the one to start.
    std::string self = fs::read_symlink("/proc/self/exe").string();
    const std::string deleted = " (deleted)";
    if (self.size() > deleted.size() && self.ends_with(deleted))
      self.resize(self.size() - deleted.size());
    std::vector<std::string> args{self,   "bridge",   "--backend",    a.backend, "--topic-suffix",
                                  suffix, "--config", a.bridge_config};
    if (a.domain >= 0) {
      args.push_back("--domain");
      args.push_back(std::to_string(a.domain));
    }
    if (!a.reliability.empty()) {
      args.push_back("--reliability");
      args.push_back(a.reliability);
    }
    if (a.realtime_priority > 0) {
      args.push_back("--realtime-priority");
      args.push_back(std::to_string(a.realtime_priority));
    }
    if (!a.push.empty()) {
      args.push_back("--push");
      args.push_back(a.push);
    }
    // The simulated world and the fall rule's contact bodies: the plan's own scenario file.
    args.push_back("--scenario");
    args.push_back(scenario_file);
    log_ = out / "bridge.log";
    status_ = out / "bridge.json";
    posix_spawn_file_actions_t files;
    posix_spawn_file_actions_init(&files);
    posix_spawn_file_actions_addopen(&files, STDOUT_FILENO, status_.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&files, STDERR_FILENO, log_.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> argv;
    for (auto& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    const int error = posix_spawn(&pid_, argv[0], &files, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&files);
    if (error != 0)
      throw std::runtime_error("cannot start `mcpc bridge`: " + std::to_string(error));
    // Its pid, for whoever must stop it when this process cannot (a test that kills this one).
    std::ofstream(out / "bridge.pid") << pid_ << "\n";
    command_ = "mcpc bridge --backend " + a.backend + " --topic-suffix " + suffix + " --scenario " +
               scenario_file + (a.push.empty() ? "" : " --push " + a.push);
  }
  ~BridgeProcess() { stop(); }
  BridgeProcess(const BridgeProcess&) = delete;
  BridgeProcess& operator=(const BridgeProcess&) = delete;

  const std::string& command() const { return command_; }
  // The exit status when it has ended already (it should not before stop()).
  std::optional<int> exited() {
    if (pid_ <= 0) return status_code_;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      status_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return pid_ <= 0 ? status_code_ : std::nullopt;
  }
  // SIGTERM, then up to 10 s for it to stop its robot and print its status.
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    for (int i = 0; i < 1000 && !exited(); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
      pid_ = -1;
    }
  }
  std::string log_tail() const {
    std::ifstream in(log_);
    std::stringstream text;
    text << in.rdbuf();
    const std::string all = text.str();
    return all.size() > 1500 ? all.substr(all.size() - 1500) : all;
  }
  nlohmann::json final_status() const {
    std::ifstream in(status_);
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty() && line[0] == '{') last = line;
    const nlohmann::json j = nlohmann::json::parse(last, nullptr, false);
    return j.is_discarded() ? nlohmann::json(nullptr) : j;
  }

 private:
  pid_t pid_ = -1;
  std::optional<int> status_code_;
  fs::path log_, status_;
  std::string command_;
};

// The bridge in this process: the backend behind its HardwareInterface, the loop on a thread.
class InProcessBridge {
 public:
  // The backend's world is the scenario's (its obstacles, its contact bodies for the fall rule),
  // as `mcpc bridge --scenario` builds it; the pushes are scheduled before the loop starts.
  InProcessBridge(const std::string& backend, bridge::BridgeConfig config,
                  const hardware::World& world, const std::vector<bridge::Push>& pushes)
      : robot_(make_robot(backend, config, world)), bridge_(*robot_, std::move(config)) {
    for (const bridge::Push& push : pushes) bridge_.schedule_push(push);
    thread_ = std::thread([this] { bridge_.run(stop_); });
  }
  ~InProcessBridge() { stop(); }
  InProcessBridge(const InProcessBridge&) = delete;
  InProcessBridge& operator=(const InProcessBridge&) = delete;
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  static std::unique_ptr<hardware::HardwareInterface> make_robot(const std::string& backend,
                                                                 bridge::BridgeConfig& config,
                                                                 const hardware::World& world) {
    hardware::BackendSetup setup = hardware::make_backend(backend, "", &world);
    config.servo_cpu = setup.servo_cpu;
    if (config.robot_yaml.empty()) config.robot_yaml = setup.robot_yaml;
    for (const auto& contact : world.contacts) config.scenario_contacts.push_back(contact.name);
    auto robot =
        std::make_unique<hardware::HardwareInterface>(std::move(setup.backend), setup.safety);
    robot->set_gains(setup.gains);
    robot->configure();
    return robot;
  }
  // Where a reference's time went inside the bridge (Bridge::Latency), as `mcpc bridge` prints it.
  nlohmann::json latency_us() const {
    const auto stage = [](const rt::LatencyHistogram::Summary& s) {
      return nlohmann::json{
          {"count", s.count}, {"p50", s.p50_us}, {"p99", s.p99_us}, {"max", s.max_us}};
    };
    const bridge::Bridge::Latency latency = bridge_.latency();
    return {{"reference_to_tick", stage(latency.reference_to_tick)},
            {"tick_to_state", stage(latency.tick_to_state)},
            {"state_handover", stage(latency.state_handover)}};
  }

 private:
  std::unique_ptr<hardware::HardwareInterface> robot_;
  bridge::Bridge bridge_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// The offline plan, read or planned; `solution` gets the planned one's primal-dual solution (the
// controller's first warm start), left empty for a plan read from its file.
planner::Plan make_plan(const RunArguments& a, planner::Scenario& scenario, const fs::path& out,
                        planner::WarmStart& solution) {
  if (!a.plan.empty()) {
    planner::Plan plan = planner::read_plan(a.plan, scenario);
    if (!a.scenario.empty() && fs::path(a.scenario).stem() != fs::path(plan.scenario_file).stem())
      std::cerr << "mcpc run: note: " << a.plan << " was planned for " << plan.scenario_file
                << "; its own scenario is used\n";
    if (!plan.solver.success)
      throw std::runtime_error(a.plan + ": the plan's solve did not succeed (" +
                               plan.solver.status + "); not streaming it");
    planner::write_plan(plan, (out / "plan.json").string());
    if (!a.solution.empty()) solution = read_solution(a.solution);
    return plan;
  }
  scenario = planner::load_scenario(a.scenario);
  planner::ProblemOptions options;
  options.discretisation = scenario.discretisation;
  options.taylor_order = scenario.taylor_order;
  options.threads = a.threads;
  planner::SolveSettings settings;
  if (!a.quiet) {
    settings.progress = [](const planner::SolveProgress& p) {
      if (p.iteration % 25 == 0) {
        std::printf("  planning: round %d iteration %d cost %.6g violation %.3g %.1f s\n",
                    p.round + 1, p.iteration, p.cost, p.violation, p.elapsed_s);
        std::fflush(stdout);
      }
    };
  }
  std::printf("mcpc run: planning %s (%zu phases)\n", scenario.name.c_str(),
              scenario.phases.size());
  const planner::PlanningOutcome outcome = planner::plan_scenario(scenario, options, settings);
  const planner::SolveResult& r = outcome.result;
  std::printf("mcpc run: %s, %d iterations, %.1f s\n", r.status.c_str(), r.iterations, r.seconds);
  const std::string plot_script =
      (fs::path(MCPC_CONFIG_DIR).parent_path() / "scripts" / "plot_plan.py").string();
  const planner::PlanOutputs written = planner::write_plan_outputs(
      outcome.plan, scenario, out.string(), a.no_plots ? std::string() : plot_script);
  std::printf("%s\n", written.summary.c_str());
  if (!r.success)
    throw std::runtime_error("the solve failed (" + r.status + "); nothing was streamed");
  if (!written.verified)
    throw std::runtime_error("the verifier rejected the plan (" + (out / "plan.json").string() +
                             "); nothing was streamed");
  solution = outcome.result.solution;
  if (solution.valid()) mpc::write_solution_file(solution, (out / "solution.json").string());
  return outcome.plan;
}

void plot(const fs::path& out) {
  const auto script = fs::path(MCPC_CONFIG_DIR).parent_path() / "scripts" / "plot_run.py";
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::vector<std::string> arguments{python, script.string(), out.string()};
  std::vector<char*> argv;
  for (auto& argument : arguments) argv.push_back(argument.data());
  argv.push_back(nullptr);
  pid_t child = -1;
  int status = 0;
  const bool ran = posix_spawnp(&child, argv[0], nullptr, nullptr, argv.data(), environ) == 0 &&
                   waitpid(child, &status, 0) == child && WIFEXITED(status) &&
                   WEXITSTATUS(status) == 0;
  if (!ran) std::cerr << "mcpc run: plotting failed (" << python << " " << script.string() << ")\n";
}

int run(const RunArguments& a) {
#if !defined(MCPC_HARDWARE_HAS_MOCK)
  static_cast<void>(a);
  std::cerr << "mcpc run: this build has no mock robot (needs libmujoco)\n";
  return 1;
#else
  if (a.scenario.empty() && a.plan.empty()) {
    std::cerr << "mcpc run: give a SCENARIO.yaml to plan, or --plan PLAN.json\n";
    return 2;
  }
  if (!a.push.empty()) check_push(a.push);
  const FaultInjection fault = parse_fault(a.inject_fault);
  if (fault.active && a.controller != "preview")
    throw std::invalid_argument("--inject-fault " + a.inject_fault +
                                " needs --controller preview (it breaks the controller's windows)");
  if (!a.solution.empty() && a.plan.empty())
    throw std::invalid_argument("--solution " + a.solution +
                                " goes with --plan (a planned scenario has its own)");
  if (!a.plan.empty() && a.solution.empty() && a.controller == "preview")
    std::cerr << "mcpc run: note: --plan without --solution: the controller's first window "
                 "starts cold (no solution to shift it from)\n";
  const fs::path out(a.out);
  fs::create_directories(out);

  bridge::BridgeConfig config;
  bridge::load_bridge_config(a.bridge_config, config);
  if (std::getenv("CYCLONEDDS_URI") == nullptr && !config.dds_profile.empty()) {
    const std::string uri = "file://" + fs::absolute(config.dds_profile).string();
    setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  }
  const hardware::mock::MockOptions mock = hardware::mock::load_mock_options(a.mock_config);

  planner::Scenario scenario;
  planner::WarmStart offline_solution;
  const planner::Plan plan = make_plan(a, scenario, out, offline_solution);

  // Topics of this run only: other runs and tests may share the machine and the domain.
  const std::string suffix =
      a.topic_suffix.empty() ? "_run" + std::to_string(getpid()) : a.topic_suffix;
  config.topic_suffix = suffix;
  if (a.domain >= 0) config.domain_id = static_cast<dds_domainid_t>(a.domain);
  config.realtime_priority = a.realtime_priority;
  if (!a.reliability.empty()) config.reliability = dds::parse_reliability(a.reliability);
  // Cyclone DDS's threads (and the client's sender threads) inherit the policy of the thread that
  // creates them: this one, raised for the time it takes to create them, below the sampler and
  // the servo thread (as `mcpc bridge` does). The planner ran before, at the default policy.
  const bool raised = a.realtime_priority > 0 &&
                      rt::set_fifo_priority(pthread_self(), std::max(1, a.realtime_priority - 3));
  if (a.realtime_priority > 0 && !raised)
    std::fprintf(stderr,
                 "mcpc run: SCHED_FIFO refused; the run's threads keep the default "
                 "scheduler\n");
  std::unique_ptr<InProcessBridge> inproc;
  std::unique_ptr<BridgeProcess> process;
  if (a.inproc) {
    std::vector<bridge::Push> pushes;
    if (!a.push.empty()) pushes.push_back(bridge::parse_push(a.push));
    inproc =
        std::make_unique<InProcessBridge>(a.backend, config, world_from_scenario(scenario), pushes);
    std::printf("mcpc run: bridge in this process, backend %s\n", a.backend.c_str());
  } else {
    process = std::make_unique<BridgeProcess>(a, suffix, out, scenario.file);
    std::printf("mcpc run: started `%s` (log %s)\n", process->command().c_str(),
                (out / "bridge.log").c_str());
  }
  std::fflush(stdout);

  bridge::BridgeClient client({a.domain, suffix, config.reliability});
  try {
    client.connect(30.0, /*need_base=*/false);
  } catch (const std::runtime_error& error) {
    std::string why = error.what();
    if (process) {
      if (const std::optional<int> code = process->exited())
        why += "; `mcpc bridge` exited with status " + std::to_string(*code) + ":\n" +
               process->log_tail();
    }
    throw std::runtime_error(why);
  }
  if (raised) {
    const sched_param normal{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  }
  std::printf(
      "mcpc run: connected to the bridge (%zu joints); settling %.1f s while its robot "
      "comes up\n",
      client.joint_names().size(), a.settle_s);
  std::fflush(stdout);

  mpc::RunOptions options;
  options.servo_rate_hz = mock.rate_hz;
  options.settle_s = a.settle_s;
  options.hold_s = a.hold_s;
  options.switch_blend_s = a.controller == "preview" ? a.switch_blend_s : 0.0;
  options.fall_height_m = mock.fall_height_m;
  options.fall_tilt_rad = mock.fall_tilt_rad;
  options.realtime_priority = a.realtime_priority;
  if (!a.quiet) {
    options.progress = [](const std::string& line) {
      std::printf("  %s\n", line.c_str());
      std::fflush(stdout);
    };
  }
  // The closed loop: the preview controller replans every cycle from the measured state, on the
  // session's thread; the sampler switches to every window it accepts.
  std::unique_ptr<mpc::PreviewController> controller;
  std::unique_ptr<mpc::StatusPublisher> status_out;
  nlohmann::json replans = nlohmann::json::array();
  // The state each accepted window was planned from, by plan id (the latency of the loop).
  struct PlannedFrom {
    double t_s = 0.0;
    mpc::StateTiming timing;
    std::int64_t ready_ns = 0;  // when the cycle that accepted it ended
  };
  std::map<std::uint64_t, PlannedFrom> planned_from;
  bool inject_now = false, injected = false;  // the fault applies to this cycle; it was injected
  std::uint64_t cycle_number = 0;
  if (a.controller == "preview") {
    mpc::ControllerConfig cc;
    cc.cycle_s = a.replan_period_s;
    cc.lookahead_s = a.lookahead_s;
    cc.deadline_s = a.replan_deadline_s;
    cc.robot_joints = client.joint_names();
    cc.window.footstep_region_m = a.footstep_region_m;
    cc.joint_error_gain = a.joint_error_gain;
    // One evaluation thread unless --threads says otherwise: the other core stays with the
    // sampler, the bridge and DDS (two solver threads on two cores made the sampler miss periods).
    cc.problem.threads = a.threads > 0 ? a.threads : 1;
    // Windows re-solve warm: the Gauss–Newton Hessian needs no memory, which IPOPT's L-BFGS
    // restarts empty at every solve (docs/controller.md).
    cc.solve.hessian = planner::Hessian::gauss_newton;
    // The warm windows' solver (docs/online_solver.md): IPOPT, or the own interior-point loop
    // with IPOPT for the first window and as recovery.
    cc.solver = a.window_solver == "own" ? mpc::WindowSolver::own : mpc::WindowSolver::ipopt;
    if (fault.active) {
      cc.window_hook = [&inject_now, &injected](planner::Window& window) {
        if (!inject_now) return;
        injected = true;
        for (planner::Placement& p : window.scenario.placements)
          p.target(0) += FaultInjection::kShift_m;
      };
    }
    controller = std::make_unique<mpc::PreviewController>(
        scenario, plan, cc, offline_solution.valid() ? &offline_solution : nullptr);
    // The window problems are kept by shape as the cycles meet them (ProblemCache), not built
    // before the run: on the walk in one process, preparing all 34 before it
    // (PreviewController::prepare_windows) made the reference stream starve in the first cycle
    // (docs/controller.md).
    if (!a.windows_dir.empty()) fs::create_directories(a.windows_dir);
    options.replan_period_s = a.replan_period_s;
    // The controller's status on rt/mcpc/controller_status (ControllerStatus_), after every cycle.
    status_out =
        std::make_unique<mpc::StatusPublisher>(client.participant(), config.reliability, suffix);
    options.replan = [&](const planner::State& measured, mpc::ReferenceSampler& sampler,
                         const mpc::StateTiming& timing) {
      controller->attach(&sampler);
      if (!controller->config().motion_clock)
        controller->config().motion_clock = [&sampler] { return sampler.counters().motion_time_s; };
      inject_now = fault.applies(measured.t_s, ++cycle_number);
      injected = false;
      const mpc::CycleReport& r = controller->cycle(measured, measured.t_s);
      status_out->publish(controller->status());
      const bool accepted = r.outcome == mpc::CycleOutcome::accepted;
      if (accepted) planned_from[r.plan_id] = {r.t_s, timing, rt::monotonic_ns()};
      replans.push_back({{"t_s", r.t_s},
                         {"window_start_s", r.window_start_s},
                         {"solve_ms", r.times.solve_ms},
                         {"cycle_ms", r.times.total_ms},
                         {"iterations", r.iterations},
                         {"status", r.status},
                         {"outcome", mpc::to_string(r.outcome)},
                         {"worst_margin", r.worst_margin},
                         {"accepted", accepted},
                         {"first_phase", r.first_phase},
                         {"plan_id", r.plan_id},
                         {"solver", r.solver}});
      if (fault.active) replans.back()["fault_injected"] = injected;
      if (accepted && !a.windows_dir.empty()) {
        // Debug: the window as `mcpc verify` reads it, verified here at 1 kHz.
        const planner::Plan& window = controller->executing_plan();
        const std::string path =
            (fs::path(a.windows_dir) / ("window_" + std::to_string(r.plan_id) + ".json")).string();
        planner::write_plan(window, path);
        replans.back()["verified"] =
            planner::verify_plan(window, controller->executing_scenario(), 1000.0).passed;
      }
      const planner::Plan& executing = controller->executing_plan();
      return executing.start_time_s() + executing.duration();
    };
  }
  const mpc::RunResult result = mpc::run_plan(client, plan, scenario, options);

  nlohmann::json bridge_final = nullptr;
  if (inproc) {
    inproc->stop();
    bridge_final = {{"latency_us", inproc->latency_us()}};
  } else {
    process->stop();
    bridge_final = process->final_status();
  }

  nlohmann::json report = result.summary();
  report["scenario"] = plan.scenario_name;
  report["plan"] = (out / "plan.json").string();
  report["backend"] = a.backend;
  report["mode"] = a.inproc ? "inproc" : "dds";
  report["controller"] = a.controller;
  if (a.controller == "preview") report["window_solver"] = a.window_solver;
  if (controller) {
    const mpc::ControllerStatus st = controller->status();
    report["replans"] = replans;
    // What the stream ended on: the offline plan (id 1) when no window ever took over.
    const bool on_offline = result.final_plan_id == 1;
    const std::string finished_on =
        on_offline ? "the offline plan" : "window plan " + std::to_string(result.final_plan_id);
    report["controller_status"] = {{"mode", mpc::to_string(st.mode)},
                                   {"finished_on", finished_on},
                                   {"finished_on_offline_plan", on_offline},
                                   {"cycles", st.cycles},
                                   {"accepted", st.accepted},
                                   {"failed", st.failed},
                                   {"refused", st.refused},
                                   {"deadline_misses", st.deadline_misses},
                                   {"deadline_stops", st.deadline_stops},
                                   {"last_fault", st.last_fault},
                                   {"lookahead_s", a.lookahead_s},
                                   {"deadline_s", a.replan_deadline_s},
                                   {"period_s", a.replan_period_s}};
    if (fault.active) report["controller_status"]["inject_fault"] = a.inject_fault;
    // The last window dropped for a fault (the controller's last_fault also names the cycles that
    // found nothing left to plan, at the end).
    report["controller_status"]["last_failure"] = nullptr;
    for (const nlohmann::json& replan : replans)
      if (!replan["accepted"].get<bool>() && replan["outcome"] != "no_window")
        report["controller_status"]["last_failure"] = replan["status"];
    // The loop's latency: from the arrival of the state a window was planned from to the first
    // reference sampled from that window (both CLOCK_MONOTONIC on this machine). Windows accepted
    // but superseded before their start were never sent.
    nlohmann::json plans = nlohmann::json::array();
    std::uint64_t not_sent = 0;
    double worst_ms = 0.0;
    for (const auto& [id, from] : planned_from) {
      const std::int64_t sent =
          id < result.plan_first_sent_ns.size() ? result.plan_first_sent_ns[id] : 0;
      if (sent == 0) {
        ++not_sent;
        continue;
      }
      const double ms = 1e-6 * static_cast<double>(sent - from.timing.arrival_ns);
      worst_ms = std::max(worst_ms, ms);
      nlohmann::json entry = {{"plan_id", id},
                              {"t_s", from.t_s},
                              {"state_to_reference_ms", ms},
                              {"state_to_ready_ms",
                               1e-6 * static_cast<double>(from.ready_ns - from.timing.arrival_ns)}};
      if (from.timing.measured_ns > 0)
        entry["measurement_to_reference_ms"] =
            1e-6 * static_cast<double>(sent - from.timing.measured_ns);
      plans.push_back(entry);
    }
    report["latency"] = {
        {"plans", plans},
        {"cycles", plans.size()},
        {"accepted_not_sent", not_sent},
        {"max_ms", plans.empty() ? nlohmann::json(nullptr) : nlohmann::json(worst_ms)}};
    report["replan_deadline_misses"] = st.deadline_misses;
    if (!a.windows_dir.empty()) {
      int verified = 0, failing = 0;
      for (const nlohmann::json& replan : replans)
        if (replan.contains("verified")) ++(replan["verified"].get<bool>() ? verified : failing);
      report["windows"] = {{"dir", a.windows_dir}, {"verified", verified}, {"failing", failing}};
    }
  }
  report["reliability"] = dds::to_string(config.reliability);
  report["push"] = a.push.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.push);
  report["servo_rate_hz"] = options.servo_rate_hz;
  report["blend_s"] = options.blend_s;
  report["hold_s"] = options.hold_s;
  report["switch_blend_s"] = options.switch_blend_s;
  report["settle_s"] = options.settle_s;
  if (!bridge_final.is_null()) report["bridge_final_status"] = bridge_final;
  mpc::write_run_csv((out / "run.csv").string(), result);
  std::ofstream(out / "run.json") << report.dump(2) << "\n";
  std::printf(
      "mcpc run: completed %s, fell %s, stream_gaps %llu, max tracking error %.4f rad (%s), "
      "contact mismatches %llu\n",
      result.completed ? "yes" : "no", result.fell ? "yes" : "no",
      static_cast<unsigned long long>(result.stream_gaps), result.max_tracking_error_rad,
      result.max_tracking_joint.c_str(),
      static_cast<unsigned long long>(result.contact_mismatches));
  if (result.fell) std::printf("mcpc run: fell: %s\n", result.fall_reason.c_str());
  if (controller) {
    const mpc::ControllerStatus st = controller->status();
    std::printf(
        "mcpc run: preview controller: %llu cycles, %llu accepted, %llu failed, %llu refused by "
        "the check, %llu deadline misses\n",
        static_cast<unsigned long long>(st.cycles), static_cast<unsigned long long>(st.accepted),
        static_cast<unsigned long long>(st.failed), static_cast<unsigned long long>(st.refused),
        static_cast<unsigned long long>(st.deadline_misses));
    if (result.final_plan_id == 1)
      std::printf(
          "mcpc run: finished on the offline plan: no window took over (controller %s, last "
          "fault: %s)\n",
          mpc::to_string(st.mode), st.last_fault.empty() ? "none" : st.last_fault.c_str());
    else
      std::printf("mcpc run: finished on window plan %llu (controller %s)\n",
                  static_cast<unsigned long long>(result.final_plan_id), mpc::to_string(st.mode));
  }
  std::printf("mcpc run: wrote %s, %s\n", (out / "run.json").c_str(), (out / "run.csv").c_str());
  if (!a.no_plots) plot(out);
#if defined(MCPC_HAVE_VIEWER)
  viewer::write_output_report(out, std::cerr);
#endif
  return result.completed && !result.fell ? 0 : 1;  // no base state: fell is unknown, not true
#endif
}

Action setup_run(CLI::App& cli) {
  auto o = std::make_shared<RunArguments>();
  cli.description(
      "Plans SCENARIO (or takes --plan) and streams the plan through the reference sampler at\n"
      "the servo rate to the robot behind a bridge over DDS: `mcpc bridge` with the same\n"
      "backend in its own process (started and stopped here), or with --inproc in this one.\n"
      "Sequence: the bridge brings its robot up (servo-on ramp, crane) while the run settles\n"
      "(--settle), a 2 s blend from the measured posture to the plan's first sample, the plan\n"
      "(motion time 0 .. T), --hold seconds of its last sample. Writes in DIR:\n"
      "  run.json   completed, fell, stream_gaps, max_tracking_error_rad, max_contact_slip_m,\n"
      "             max_base_estimate_error_m, contact_mismatches, deadline_misses, replans\n"
      "  run.csv    planned (q_), commanded (cmd_) and measured (q_measured_) joints, base\n"
      "             estimated (base_) and true (base_true_), planned and measured contact forces\n"
      "  run.png    plots (scripts/plot_run.py), report.html (the viewer), plan.json beside them\n"
      "--controller preview replans every --replan-period from the measured state (the\n"
      "preview controller, docs/controller.md): each accepted window takes over at its start;\n"
      "run.json lists every replan (replans) and the controller's counts.\n"
      "Exit status 0 when the run completed and the robot did not fall. docs/run.md.");
  cli.add_option("SCENARIO", o->scenario, "scenario YAML to plan (not needed with --plan)");
  cli.add_option("--plan", o->plan, "stream this plan.json instead of planning");
  cli.add_option("--solution", o->solution,
                 "with --plan: its solve's solution.json (written beside the plan by mcpc run), "
                 "which the preview controller's first window is shifted from");
  cli.add_option("--backend", o->backend,
                 "mock: the simulated robot (MuJoCo); hrp2-sim: the HRP-2 CAN layer over socket "
                 "pairs and simulated CiA 402 drives moving the same simulated robot")
      ->check(CLI::IsMember({"mock", "hrp2-sim"}))
      ->capture_default_str();
  cli.add_option("-o,--output", o->out, "output directory")->capture_default_str();
  cli.add_flag("--inproc", o->inproc, "run the bridge and its robot in this process");
  cli.add_option("--controller", o->controller,
                 "off: stream the offline plan; preview: replan every cycle from the measured "
                 "state (the preview controller)")
      ->check(CLI::IsMember({"off", "preview"}))
      ->capture_default_str();
  cli.add_option("--push", o->push,
                 "N@T[:+x|-x|+y|-y]: push the mock's base with N newtons for 0.1 s at motion "
                 "time T (+x forward by default); passed to `mcpc bridge --push`");
  cli.add_option("--config", o->mock_config, "mock robot configuration (servo rate, fall rule)")
      ->capture_default_str();
  cli.add_option("--bridge-config", o->bridge_config, "bridge YAML")->capture_default_str();
  cli.add_option("--domain", o->domain, "DDS domain (-1: the profile's default)");
  cli.add_option("--topic-suffix", o->topic_suffix,
                 "appended to every topic name (default: _run<pid>)");
  cli.add_option("--reliability", o->reliability,
                 "reliable or best_effort for every topic of the run, on both ends (default: the "
                 "bridge configuration's)")
      ->check(CLI::IsMember({"reliable", "best_effort"}));
  cli.add_option("--settle", o->settle_s, "seconds to hold while the robot comes up")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cli.add_option("--hold", o->hold_s, "seconds to hold the plan's last sample")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cli.add_option("--realtime-priority", o->realtime_priority,
                 "SCHED_FIFO priority of the sampler's thread and of the bridge's servo thread "
                 "(DDS threads 3 below) when the system allows it; 0: default scheduler")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  cli.add_option("--threads", o->threads, "planner threads (0: all cores)");
  cli.add_option("--replan-period", o->replan_period_s, "preview: seconds between replans")
      ->check(CLI::Range(0.01, 10.0))
      ->capture_default_str();
  cli.add_option("--lookahead", o->lookahead_s,
                 "preview: δ, a window starts this far ahead of its measured state (the "
                 "expected solve time)")
      ->check(CLI::Range(0.0, 5.0))
      ->capture_default_str();
  cli.add_option("--replan-deadline", o->replan_deadline_s,
                 "preview: wall-time limit of a window's solve (s)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  cli.add_option("--footstep-region", o->footstep_region_m,
                 "preview: the footsteps a window makes are free within ± this (m) in x and y")
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  cli.add_option("--joint-feedback", o->joint_error_gain,
                 "preview: share of the measured joint error a window starts from (1: the measured "
                 "joints; 0: the reference joints and the measured base)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cli.add_option("--switch-blend", o->switch_blend_s,
                 "preview: seconds over which the sampler fades the reference's offset at a "
                 "window switch (bumpless transfer; 0: switch exactly)")
      ->check(CLI::Range(0.0, 2.0))
      ->capture_default_str();
  cli.add_option("--solver", o->window_solver,
                 "preview: the warm windows' solver: ipopt, or own (mcpc's interior-point loop, "
                 "IPOPT for the first window and when it fails; docs/online_solver.md)")
      ->check(CLI::IsMember({"ipopt", "own"}))
      ->capture_default_str();
  cli.add_option("--windows", o->windows_dir,
                 "preview (debug): write every accepted window's plan.json here and verify it");
  cli.add_option("--inject-fault", o->inject_fault,
                 "preview (test hook): make windows unsolvable (their placements moved 0.4 m): "
                 "all-replans, unreachable@T0-T1 (measured motion time in [T0, T1) s) or "
                 "unreachable#N0-N1 (cycles N0..N1, from 1)");
  cli.add_flag("--no-plots", o->no_plots, "skip the plots");
  cli.add_flag("--quiet", o->quiet, "no progress lines");
  return [o] { return run(*o); };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(run, "run",
                          "plan a scenario and stream it to the mock robot, open loop or "
                          "replanned by the preview controller",
                          setup_run);

}  // namespace mcpc::app
