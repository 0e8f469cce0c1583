// RNEA in double on the HRP-2-class model with a floating base. `mcpc bench model [--json]`.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <iostream>
#include <random>

#include "bench_support.hpp"
#include "mcpc/model/algorithms.hpp"
#include "mcpc/model/robot.hpp"

namespace {

using namespace mcpc::model;

const Robot& hrp2() {
  static const Robot robot = load_robot(std::string(MCPC_CONFIG_DIR) + "/robots/hrp2/hrp2.yaml");
  return robot;
}

void BM_RneaFloatingBase(benchmark::State& state) {
  const Model& model = hrp2().model;
  Data data(model);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = model.joint_count();
  Eigen::VectorXd q(n), dq(n), ddq(n);
  for (int i = 0; i < n; ++i) {
    q(i) = u(rng);
    dq(i) = u(rng);
    ddq(i) = u(rng);
  }
  BaseState base = hrp2().half_sitting_base;
  base.w = {0.1, -0.2, 0.3};
  base.v = {0.2, 0.0, -0.1};
  for (auto _ : state) {
    rnea(model, data, base, q, dq, ddq);
    benchmark::DoNotOptimize(data.tau.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_RneaFloatingBase)->MinTime(0.05);

}  // namespace

int main(int argc, char** argv) {
  try {
    CLI::App cli("RNEA on the HRP-2 model, floating base: median and worst case over repetitions.",
                 "mcpc bench model");
    bool json = false;
    int repetitions = 30;
    mcpc::bench::add_summary_options(cli, json, repetitions);
    if (const auto done = mcpc::bench::parse_command_line(cli, argc, argv, true)) return *done;
    const auto results = mcpc::bench::run_benchmarks(argc, argv, repetitions, json);
    const auto& rnea = results.at("BM_RneaFloatingBase");
    if (json) {
      std::printf("{\"rnea_ns_median\": %.1f, \"rnea_ns_max\": %.1f, \"repetitions\": %d}\n",
                  rnea.median_ns, rnea.max_ns, rnea.repetitions);
    } else {
      std::printf(
          "RNEA, HRP-2-class model, floating base (nv = %d), %d repetitions:\n"
          "  median %.1f ns, worst %.1f ns, best %.1f ns (bar: 3000 ns)\n",
          hrp2().model.velocity_dimension(), rnea.repetitions, rnea.median_ns, rnea.max_ns,
          rnea.min_ns);
    }
  } catch (const std::exception& error) {
    std::cerr << "mcpc bench model: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
