// `mcpc bench NAME [--json] [ARGS...]`: runs the Google Benchmark program mcpc_bench_NAME that
// was built beside mcpc (tests/bench) and passes the arguments on; it prints the figures.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "command.hpp"

namespace mcpc::app {
namespace {

std::filesystem::path program_directory() {
  return std::filesystem::read_symlink("/proc/self/exe").parent_path();
}

std::vector<std::string> available_benchmarks() {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(program_directory())) {
    const std::string file = entry.path().filename().string();
    if (file.starts_with("mcpc_bench_")) names.push_back(file.substr(11));
  }
  std::sort(names.begin(), names.end());
  return names;
}

struct BenchOptions {
  std::string name;
  std::vector<std::string> arguments;  // passed on to the benchmark program
};

int run_bench(const BenchOptions& options) {
  const auto program = program_directory() / ("mcpc_bench_" + options.name);
  if (!std::filesystem::exists(program)) {
    std::cerr << "mcpc bench: no benchmark '" << options.name << "' (looked for "
              << program.string() << "); available:";
    for (const auto& available : available_benchmarks()) std::cerr << " " << available;
    std::cerr << "\n";
    return 2;
  }
  std::vector<std::string> storage{program.string()};
  storage.insert(storage.end(), options.arguments.begin(), options.arguments.end());
  std::vector<char*> args;
  for (auto& arg : storage) args.push_back(arg.data());
  args.push_back(nullptr);
  ::execv(program.c_str(), args.data());
  std::cerr << "mcpc bench: could not run " << program.string() << "\n";
  return 1;
}

Action setup_bench(CLI::App& cli) {
  auto options = std::make_shared<BenchOptions>();
  cli.description(
      "Runs the Google Benchmark program built for NAME (tests/bench) and prints medians and\n"
      "worst cases; --json prints the summary as one JSON object. Everything after NAME goes to\n"
      "the benchmark program (build/bin/mcpc_bench_NAME --help lists its options).\n"
      "  model    RNEA on the HRP-2 model (rnea_ns_median, rnea_ns_max)\n"
      "  taylor   Taylor-interval RNEA and interval Jacobians\n"
      "  plan     cold solves of the shipped scenarios (taylor and grid, each with its own\n"
      "           Hessian; the other Hessians of --hessians a,b under hessian_comparison) and\n"
      "           the walk's NLP evaluation on 1 and all threads (--scenarios a,b, --no-solves,\n"
      "           --max-iterations N); each row's cost is eq. (6.1), regularisation the rest\n"
      "  dds      reference -> bridge -> state round trips beside ddsperf, an echo with our\n"
      "           message types and two bare thread hand-offs (--seconds N, --rounds N,\n"
      "           --rates 200,1000, --series LIST, --cpu LIST: pin all processes, --far-cpu\n"
      "           LIST: the far ends, --bridge-priority N, --send direct|decoupled)\n"
      "  bridge   bridge servo-loop jitter over the CAN layer\n"
      "  warmstart the preview controller's window replans, warm against cold on the same\n"
      "           windows, from seeded perturbed states (--scenario a,b, --cycles N, --seed S,\n"
      "           --deadline S, --solver ipopt|own, --no-cold)\n"
      "  latency  the closed loop's latency: a state's arrival at the controller to the first\n"
      "           reference of the window planned from it, over `mcpc run --controller preview`\n"
      "           on the mock through DDS (--scenario walk_4_steps|weight_shift, --lookahead S,\n"
      "           --replan-deadline S, --plan P --solution S: a saved plan, --keep DIR)");
  cli.add_option("NAME", options->name,
                 "the benchmark: model, taylor, plan, dds, bridge, warmstart, latency")
      ->required();
  // What follows NAME (--json, the benchmark's options) belongs to the benchmark program.
  cli.prefix_command();
  std::string available;
  for (const auto& name : available_benchmarks()) available += " " + name;
  cli.footer("ARGS after NAME are passed on to the benchmark program. Built here:" + available);
  return [options, &cli] {
    // prefix_command() leaves what follows NAME in the remaining arguments.
    for (const std::string& extra : cli.remaining()) options->arguments.push_back(extra);
    return run_bench(*options);
  };
}

}  // namespace

MCPC_REGISTER_CLI_COMMAND(
    bench, "bench",
    "run a benchmark (model, taylor, plan, dds, bridge, warmstart, latency) and print its "
    "figures",
    setup_bench);

}  // namespace mcpc::app
