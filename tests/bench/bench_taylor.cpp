// Taylor-interval machinery on the HRP-2-class model with a floating base and both feet in
// contact. `mcpc bench taylor [--json]`:
//   rnea_double       model::rnea on doubles (the reference)
//   rnea_taylor       the same templated rnea on Taylor<double, 5> (values only; bar ≤ 20× double)
//   interval_values   one interval: torques + contact forces as order-5 polynomials and their ρ
//   interval_jacobian the same with the exact Jacobian of every ρ (closed-form RNEA derivatives,
//                     duals for the contact part; bar ≤ 300× the double RNEA, goal 150×)
//   interval_jacobian_forward_mode
//                     the same by the forward-mode reference (duals through the whole model,
//                     K = 36), the previous production path, for the before/after in one run
//   window            a receding-horizon window of 20 independent intervals with their Jacobians,
//                     once on one thread and once on a pool of 2 threads (one evaluator each);
//                     reported as wall time per interval beside the single-thread figure, which
//                     stays the headline
#include <benchmark/benchmark.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../planner/planner_test_support.hpp"
#include "bench_support.hpp"
#include "mcpc/model/algorithms.hpp"
#include "mcpc/planner/interval_jacobian.hpp"
#include "mcpc/taylor/taylor.hpp"

namespace {

using namespace mcpc;
using T5 = taylor::Taylor<double, 5>;

const planner::test::Hrp2Fixture& hrp2() {
  static const planner::test::Hrp2Fixture fixture = planner::test::load_hrp2(MCPC_CONFIG_DIR);
  return fixture;
}

const planner::test::RandomInterval& interval() {
  static const planner::test::RandomInterval r = planner::test::random_interval(hrp2(), 7, 1.0);
  return r;
}

void BM_RneaDouble(benchmark::State& state) {
  const model::Model& m = hrp2().robot.model;
  model::Data data(m);
  const int nc = static_cast<int>(hrp2().half_sitting.size());
  Eigen::VectorXd x(nc), dx(nc), ddx(nc);
  interval().sample(0.3, x, dx, ddx);
  const model::BaseState base = planner::base_state_from_coordinates<double>(x, dx, ddx);
  const Eigen::VectorXd q = x.tail(m.joint_count()), dq = dx.tail(m.joint_count()),
                        ddq = ddx.tail(m.joint_count());
  for (auto _ : state) {
    model::rnea(m, data, base, q, dq, ddq);
    benchmark::DoNotOptimize(data.tau.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_RneaDouble)->MinTime(0.05);

void BM_RneaTaylor(benchmark::State& state) {
  const model::Model& m = hrp2().robot.model;
  model::DataTpl<T5> data(m);
  auto [x, dx, ddx] = interval().taylor<5>();
  const model::BaseStateTpl<T5> base = planner::base_state_from_coordinates<T5>(x, dx, ddx);
  const int n = m.joint_count();
  const model::VectorX<T5> q = x.tail(n), dq = dx.tail(n), ddq = ddx.tail(n);
  for (auto _ : state) {
    model::rnea(m, data, base, q, dq, ddq);
    benchmark::DoNotOptimize(data.tau.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_RneaTaylor)->MinTime(0.05);

planner::IntervalParameters parameters() {
  const auto& r = interval();
  return {r.interval, r.phase_s, r.local, r.beta_start, r.beta_end};
}

void BM_IntervalValues(benchmark::State& state) {
  planner::IntervalEvaluator<5> evaluator(hrp2().robot.model, hrp2().feet);
  const planner::IntervalParameters p = parameters();
  Eigen::MatrixXd a, rho;
  for (auto _ : state) {
    const bool ok = evaluator.evaluate(p, a, rho);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(rho.data());
  }
}
BENCHMARK(BM_IntervalValues)->MinTime(0.05);

template <int K>
void BM_IntervalJacobian(benchmark::State& state) {
  planner::IntervalEvaluator<5, K> evaluator(hrp2().robot.model, hrp2().feet);
  const planner::IntervalParameters p = parameters();
  Eigen::MatrixXd a, rho, jacobian;
  for (auto _ : state) {
    const bool ok = evaluator.evaluate_with_jacobian(p, a, rho, jacobian);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(jacobian.data());
  }
}
BENCHMARK(BM_IntervalJacobian<36>)->MinTime(0.05);

void BM_IntervalJacobianForwardMode(benchmark::State& state) {
  planner::IntervalEvaluator<5, 36> evaluator(hrp2().robot.model, hrp2().feet);
  const planner::IntervalParameters p = parameters();
  Eigen::MatrixXd a, rho, jacobian;
  for (auto _ : state) {
    const bool ok = evaluator.evaluate_with_jacobian_forward_mode(p, a, rho, jacobian);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(jacobian.data());
  }
}
BENCHMARK(BM_IntervalJacobianForwardMode)->MinTime(0.05);

constexpr int kWindowIntervals = 20;

std::vector<planner::IntervalParameters> window_parameters() {
  std::vector<planner::IntervalParameters> window;
  for (int k = 0; k < kWindowIntervals; ++k) {
    const planner::test::RandomInterval r =
        planner::test::random_interval(hrp2(), 100 + static_cast<std::uint64_t>(k), 1.0);
    window.push_back({r.interval, r.phase_s, r.local, r.beta_start, r.beta_end});
  }
  return window;
}

// A fixed pool of worker threads, each with its own evaluator and outputs; run() hands out the
// window's intervals through an atomic counter, the calling thread working as the last worker.
class WindowPool {
 public:
  explicit WindowPool(int threads) : workers_(static_cast<std::size_t>(threads)) {
    for (Worker& w : workers_)
      w.evaluator =
          std::make_unique<planner::IntervalEvaluator<5>>(hrp2().robot.model, hrp2().feet);
    for (int t = 0; t + 1 < threads; ++t)
      threads_.emplace_back([this, t] { loop(workers_[static_cast<std::size_t>(t)]); });
  }
  ~WindowPool() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  WindowPool(const WindowPool&) = delete;
  WindowPool& operator=(const WindowPool&) = delete;

  // Evaluates every interval of `window`; returns whether all succeeded.
  bool run(const std::vector<planner::IntervalParameters>& window) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      window_ = &window;
      next_.store(0);
      pending_ = static_cast<int>(threads_.size());
      ok_.store(true);
      ++generation_;
    }
    wake_.notify_all();
    work(workers_.back());
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    return ok_.load();
  }

 private:
  struct Worker {
    std::unique_ptr<planner::IntervalEvaluator<5>> evaluator;
    Eigen::MatrixXd a, rho, jacobian;
  };
  void work(Worker& w) {
    for (int k = next_.fetch_add(1); k < static_cast<int>(window_->size()); k = next_.fetch_add(1))
      if (!w.evaluator->evaluate_with_jacobian((*window_)[static_cast<std::size_t>(k)], w.a, w.rho,
                                               w.jacobian))
        ok_.store(false);
  }
  void loop(Worker& w) {
    long seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      work(w);
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        --pending_;
      }
      done_.notify_one();
    }
  }

  std::vector<Worker> workers_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::vector<planner::IntervalParameters>* window_ = nullptr;
  std::atomic<int> next_{0};
  std::atomic<bool> ok_{true};
  int pending_ = 0;
  long generation_ = 0;
  bool stop_ = false;
};

// Wall time of one whole window (divide by 20 for the time per interval).
void BM_Window(benchmark::State& state) {
  const std::vector<planner::IntervalParameters> window = window_parameters();
  WindowPool pool(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const bool ok = pool.run(window);
    benchmark::DoNotOptimize(ok);
  }
}
BENCHMARK(BM_Window)->Arg(1)->Arg(2)->MinTime(0.2)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  try {
    CLI::App cli(
        "Taylor-interval RNEA and interval Jacobians of the HRP-2 model: medians and worst cases.",
        "mcpc bench taylor");
    bool json = false;
    int repetitions = 15;
    mcpc::bench::add_summary_options(cli, json, repetitions);
    if (const auto done = mcpc::bench::parse_command_line(cli, argc, argv, true)) return *done;
    const auto results = mcpc::bench::run_benchmarks(argc, argv, repetitions, json);
    const auto& rnea_double = results.at("BM_RneaDouble");
    const auto& rnea_taylor = results.at("BM_RneaTaylor");
    const auto& values = results.at("BM_IntervalValues");
    const auto& jacobian = results.at("BM_IntervalJacobian<36>");
    const auto found_forward = results.find("BM_IntervalJacobianForwardMode");
    const double forward_mode =
        found_forward == results.end() ? 0.0 : found_forward->second.median_ns;
    // Per-interval wall time of the 20-interval window (absent when filtered out).
    auto per_interval = [&](const char* name) {
      const auto found = results.find(name);
      return found == results.end() ? 0.0 : found->second.median_ns / kWindowIntervals;
    };
    const double window_serial = per_interval("BM_Window/1");
    const double window_parallel = per_interval("BM_Window/2");
    if (json) {
      std::printf(
          "{\"rnea_double_ns\": %.1f, \"rnea_taylor_ns\": %.1f, \"interval_jacobian_ns\": %.1f, "
          "\"interval_values_ns\": %.1f, \"rnea_taylor_ratio\": %.2f, "
          "\"interval_jacobian_ratio\": %.1f, \"interval_jacobian_max_ns\": %.1f, "
          "\"interval_jacobian_forward_mode_ns\": %.1f, "
          "\"window20_1thread_ns_per_interval\": %.1f, \"window20_2threads_ns_per_interval\": "
          "%.1f, "
          "\"window20_2threads_ns\": %.1f, \"repetitions\": %d, \"machine\": %s}\n",
          rnea_double.median_ns, rnea_taylor.median_ns, jacobian.median_ns, values.median_ns,
          rnea_taylor.median_ns / rnea_double.median_ns, jacobian.median_ns / rnea_double.median_ns,
          jacobian.max_ns, forward_mode, window_serial, window_parallel,
          window_parallel * kWindowIntervals, rnea_double.repetitions,
          mcpc::bench::machine_json().c_str());
      return 0;
    }
    const planner::IntervalEvaluator<5> evaluator(hrp2().robot.model, hrp2().feet);
    std::printf(
        "HRP-2-class model, floating base (nv = %d), both feet in contact (%d points), "
        "Taylor order 5, %d repetitions (medians; worst in brackets):\n",
        hrp2().robot.model.velocity_dimension(), 8, rnea_double.repetitions);
    auto row = [&](const char* what, const mcpc::bench::Summary& s, const char* note) {
      std::printf("  %-42s %12.1f ns (%10.1f)  %6.1fx double RNEA  %s\n", what, s.median_ns,
                  s.max_ns, s.median_ns / rnea_double.median_ns, note);
    };
    row("RNEA, double", rnea_double, "");
    row("RNEA, Taylor<double, 5> (values only)", rnea_taylor, "bar: <= 20x");
    row("interval: torques+forces rho, values", values, "");
    std::printf("  %s\n", mcpc::bench::machine_text().c_str());
    row("interval: rho + full Jacobian", jacobian, "bar: <= 300x, goal 150x");
    if (found_forward != results.end())
      row("the same by forward mode (previous path)", found_forward->second, "");
    std::printf(
        "  window of %d intervals with Jacobians, wall time per interval: %.1f ns on 1 thread, "
        "%.1f ns on a pool of 2 threads (not the headline figure; the 10 Hz controller's budget "
        "is about 10 ms for values, Jacobian and line search of an 18-interval window)\n",
        kWindowIntervals, window_serial, window_parallel);
    std::printf("  Jacobian: %d x %d, %d structurally non-zero entries\n", evaluator.row_count(),
                evaluator.parameter_count(), evaluator.structural_nonzeros());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcpc_bench_taylor: %s\n", e.what());
    return 1;
  }
  return 0;
}
