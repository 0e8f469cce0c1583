// Shared main-side support for mcpc's Google Benchmark programs (tests/bench/bench_*.cpp).
//
// Each program registers ordinary Google Benchmark functions and then, in its own main(), calls
// run_benchmarks() to run them with repetitions and obtain per-benchmark medians and worst cases.
// `mcpc bench NAME [--json]` runs the program mcpc_bench_NAME and passes its arguments on.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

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

// Order statistics of raw samples (any unit); `samples` is sorted in place.
double percentile(std::vector<double>& samples, double fraction);

// Removes `flag` from argv if present and says whether it was there.
bool take_flag(int& argc, char** argv, std::string_view flag);

// Removes `--name=VALUE` (or `--name VALUE`) from argv and returns VALUE, or `fallback`.
std::string take_option(int& argc, char** argv, std::string_view name, std::string fallback);

// Runs the registered benchmarks (Google Benchmark flags in argv are honoured) with the given
// number of repetitions and returns, per benchmark name, the statistics over repetitions. When
// `quiet` is false, Google Benchmark's console table is printed to stderr as well.
std::map<std::string, Summary> run_benchmarks(int argc, char** argv, int repetitions, bool quiet);

}  // namespace mcpc::bench
