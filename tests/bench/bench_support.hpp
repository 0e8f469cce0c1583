// Shared main-side support for mcpc's Google Benchmark programs (tests/bench/bench_*.cpp).
//
// Each program registers ordinary Google Benchmark functions and then, in its own main(), calls
// run_benchmarks() to run them with repetitions and obtain per-benchmark medians and worst cases.
// `mcpc bench NAME [--json]` runs the program mcpc_bench_NAME and passes its arguments on; each
// program defines its options with CLI11 and reads them with parse_command_line().
#pragma once

#include <CLI/CLI.hpp>

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cli_parse.hpp"  // app/: how every mcpc program parses (CLI11)

namespace mcpc::bench {

// Statistics over the repetitions of one benchmark: each repetition's real time per iteration.
struct Summary {
  double median_ns = 0.0;
  double max_ns = 0.0;
  double min_ns = 0.0;
  int repetitions = 0;
};

// The machine and build every figure was measured on, so that figures from different machines
// are never compared blind: CPU brand string and family/model/stepping (CPUID), cache sizes per
// level (CPUID leaf 4 on Intel, 0x8000001D on AMD), the vector ISA the CPU offers and the one the
// program was compiled for, compiler and build flags.
struct Machine {
  std::string cpu;     // e.g. "AMD EPYC 9R14 96-Core Processor (family 25 model 17 stepping 1)"
  std::string caches;  // e.g. "L1d 32 KiB, L1i 32 KiB, L2 1024 KiB, L3 32768 KiB"
  std::string isa;     // e.g. "CPU: AVX-512F AVX2 FMA; compiled for AVX-512F"
  std::string build;   // compiler and flags
};
const Machine& machine();
// One line of text ("machine: ..."), and a JSON object with the four fields.
std::string machine_text();
std::string machine_json();

// "a,b,c" -> {"a", "b", "c"} (empty items dropped): the benches' list options.
std::vector<std::string> split_list(const std::string& text);

// Order statistics of raw samples (any unit); `samples` is sorted in place.
double percentile(std::vector<double>& samples, double fraction);

// Parses the program's own options, defined on `cli` (named "mcpc bench NAME"), with CLI11 as
// every mcpc command does (app/cli_parse.hpp): --help prints the generated help, a bad value
// names the option and what it expects. With `benchmark_flags`, what CLI11 does not know (Google
// Benchmark's --benchmark_* flags) stays in argc/argv for run_benchmarks(); without, it is an
// error. Returns the exit status when the program should end now (0 after --help, 2 on an
// error), nothing otherwise.
std::optional<int> parse_command_line(CLI::App& cli, int& argc, char** argv, bool benchmark_flags);

// The options of every program that runs Google Benchmark functions through run_benchmarks():
// --json (print the summary as one JSON object) and --repetitions N (> 0; `repetitions` holds
// the program's default).
void add_summary_options(CLI::App& cli, bool& json, int& repetitions);

// Runs the registered benchmarks (Google Benchmark flags in argv are honoured) with the given
// number of repetitions and returns, per benchmark name, the statistics over repetitions. When
// `quiet` is false, Google Benchmark's console table is printed to stderr as well.
std::map<std::string, Summary> run_benchmarks(int argc, char** argv, int repetitions, bool quiet);

}  // namespace mcpc::bench
