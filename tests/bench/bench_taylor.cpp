// Taylor-interval machinery on the HRP-2-class model with a floating base and both feet in
// contact. `mcpc bench taylor [--json]`:
//   rnea_double       model::rnea on doubles (the reference)
//   rnea_taylor       the same templated rnea on Taylor<double, 5> (values only; bar ≤ 20× double)
//   interval_values   one interval: torques + contact forces as order-5 polynomials and their ρ
//   interval_jacobian the same with the exact Jacobian of every ρ (bar ≤ 1 ms); chunk sizes
//                     K = 24 (the default, reported), 12, 18, 36 for comparison
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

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
BENCHMARK(BM_IntervalJacobian<24>)->MinTime(0.05);
BENCHMARK(BM_IntervalJacobian<12>)->MinTime(0.05);
BENCHMARK(BM_IntervalJacobian<18>)->MinTime(0.05);
BENCHMARK(BM_IntervalJacobian<36>)->MinTime(0.05);

}  // namespace

int main(int argc, char** argv) {
  try {
    const bool json = mcpc::bench::take_flag(argc, argv, "--json");
    const int repetitions = std::stoi(mcpc::bench::take_option(argc, argv, "--repetitions", "15"));
    const auto results = mcpc::bench::run_benchmarks(argc, argv, repetitions, json);
    const auto& rnea_double = results.at("BM_RneaDouble");
    const auto& rnea_taylor = results.at("BM_RneaTaylor");
    const auto& values = results.at("BM_IntervalValues");
    const auto& jacobian = results.at("BM_IntervalJacobian<24>");
    if (json) {
      std::printf(
          "{\"rnea_double_ns\": %.1f, \"rnea_taylor_ns\": %.1f, \"interval_jacobian_ns\": %.1f, "
          "\"interval_values_ns\": %.1f, \"rnea_taylor_ratio\": %.2f, \"repetitions\": %d}\n",
          rnea_double.median_ns, rnea_taylor.median_ns, jacobian.median_ns, values.median_ns,
          rnea_taylor.median_ns / rnea_double.median_ns, rnea_double.repetitions);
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
    row("interval: rho + full Jacobian (K = 24)", jacobian, "bar: <= 1e6 ns");
    row("interval: rho + full Jacobian (K = 12)", results.at("BM_IntervalJacobian<12>"), "");
    row("interval: rho + full Jacobian (K = 18)", results.at("BM_IntervalJacobian<18>"), "");
    row("interval: rho + full Jacobian (K = 36)", results.at("BM_IntervalJacobian<36>"), "");
    std::printf("  Jacobian: %d x %d, %d structurally non-zero entries\n", evaluator.row_count(),
                evaluator.parameter_count(), evaluator.structural_nonzeros());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mcpc_bench_taylor: %s\n", e.what());
    return 1;
  }
  return 0;
}
