// `mcpc bench NAME [--json] [ARGS...]`: runs the Google Benchmark program mcpc_bench_NAME that
// was built beside mcpc (tests/bench) and passes the arguments on; it prints the figures.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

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

int run_bench(int argc, char** argv) {
  if (argc < 1) {
    std::cerr << "usage: mcpc bench NAME [--json] [ARGS...]\navailable:";
    for (const auto& name : available_benchmarks()) std::cerr << " " << name;
    std::cerr << "\n";
    return 2;
  }
  const std::string name = argv[0];
  const auto program = program_directory() / ("mcpc_bench_" + name);
  if (!std::filesystem::exists(program)) {
    std::cerr << "mcpc bench: no benchmark '" << name << "' (looked for " << program.string()
              << "); available:";
    for (const auto& available : available_benchmarks()) std::cerr << " " << available;
    std::cerr << "\n";
    return 2;
  }
  std::vector<std::string> storage{program.string()};
  for (int i = 1; i < argc; ++i) storage.emplace_back(argv[i]);
  std::vector<char*> args;
  for (auto& arg : storage) args.push_back(arg.data());
  args.push_back(nullptr);
  ::execv(program.c_str(), args.data());
  std::cerr << "mcpc bench: could not run " << program.string() << "\n";
  return 1;
}

}  // namespace

MCPC_REGISTER_COMMAND(bench, "bench",
                      "run a benchmark (model, taylor, plan, dds, bridge) and print its figures",
                      "usage: mcpc bench NAME [--json] [ARGS...]\n\n"
                      "Runs the Google Benchmark program built for NAME (tests/bench) and prints\n"
                      "medians and worst cases; --json prints the summary as one JSON object.\n"
                      "  model    RNEA on the HRP-2 model (rnea_ns_median, rnea_ns_max)\n"
                      "  taylor   Taylor-interval RNEA and interval Jacobians\n"
                      "  plan     cold solves of the shipped scenarios (taylor and grid) and the\n"
                      "           walk's NLP evaluation on 1 and all threads (--scenarios a,b,\n"
                      "           --no-solves, --max-iterations N)\n"
                      "  dds      reference -> bridge -> state round trips beside ddsperf, an\n"
                      "           echo with our message types and two bare thread hand-offs\n"
                      "           (--seconds N, --rounds N, --rates 200,1000, --series LIST,\n"
                      "           --cpu LIST: pin all processes, --far-cpu LIST: the far ends,\n"
                      "           --bridge-priority N, --send direct|decoupled; `mcpc bench dds\n"
                      "           --help` lists them all)\n"
                      "  bridge   bridge servo-loop jitter over the CAN layer\n",
                      run_bench);

}  // namespace mcpc::app
