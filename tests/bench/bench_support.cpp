#include "bench_support.hpp"

#include <benchmark/benchmark.h>
#include <cpuid.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace mcpc::bench {
namespace {

// Collects each repetition's adjusted real time (per iteration, in ns) by benchmark name.
class CollectingReporter : public benchmark::BenchmarkReporter {
 public:
  explicit CollectingReporter(bool quiet) : quiet_(quiet) {
    console_.SetOutputStream(&std::cerr);
    console_.SetErrorStream(&std::cerr);
  }

  bool ReportContext(const Context& context) override {
    if (!quiet_) console_.ReportContext(context);
    return true;
  }

  void ReportRuns(const std::vector<Run>& runs) override {
    if (!quiet_) console_.ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type != Run::RT_Iteration || run.error_occurred) continue;
      std::string name = run.run_name.function_name;
      if (!run.run_name.args.empty()) name += "/" + run.run_name.args;
      const double scale = benchmark::GetTimeUnitMultiplier(run.time_unit);
      samples_[name].push_back(run.GetAdjustedRealTime() / scale * 1e9);
    }
  }

  void Finalize() override {
    if (!quiet_) console_.Finalize();
  }

  std::map<std::string, std::vector<double>>& samples() { return samples_; }

 private:
  bool quiet_;
  benchmark::ConsoleReporter console_;
  std::map<std::string, std::vector<double>> samples_;
};

}  // namespace

namespace {

// std::ostringstream throughout: GCC 12 reports false -Wrestrict on chains of std::string
// operator+ at -O3 (GCC PR 105329).
std::string cpu_description() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  std::string brand;
  if (__get_cpuid(0x80000000u, &a, &b, &c, &d) && a >= 0x80000004u) {
    for (unsigned leaf = 0x80000002u; leaf <= 0x80000004u; ++leaf) {
      unsigned r[4] = {0, 0, 0, 0};
      __get_cpuid(leaf, &r[0], &r[1], &r[2], &r[3]);
      brand.append(reinterpret_cast<const char*>(r), sizeof(r));
    }
    brand = brand.c_str();  // up to the terminating NUL
    const auto first = brand.find_first_not_of(' ');
    const auto last = brand.find_last_not_of(' ');
    brand = first == std::string::npos ? std::string() : brand.substr(first, last - first + 1);
  }
  std::ostringstream out;
  out << brand;
  if (__get_cpuid(1, &a, &b, &c, &d)) {
    unsigned family = (a >> 8) & 0xF, model = (a >> 4) & 0xF;
    if (family == 0xF) family += (a >> 20) & 0xFF;
    if (family == 0x6 || family >= 0xF) model += ((a >> 16) & 0xF) << 4;
    out << " (family " << family << " model " << model << " stepping " << (a & 0xF) << ")";
  }
  return out.str();
}

// Deterministic cache parameters: Intel leaf 4, AMD leaf 0x8000001D (same layout); AMD's older
// leaves 0x80000005 (L1) and 0x80000006 (L2, L3) when those are absent (as under some
// hypervisors). Sizes as CPUID reports them.
std::string cache_description() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  __get_cpuid(0, &a, &b, &c, &d);
  const bool amd = b == 0x68747541u;  // "Auth"enticAMD
  const unsigned leaf = amd ? 0x8000001Du : 4u;
  std::ostringstream out;
  bool any = false;
  for (unsigned index = 0; index < 16; ++index) {
    if (!__get_cpuid_count(leaf, index, &a, &b, &c, &d)) break;
    const unsigned type = a & 0x1F;
    if (type == 0) break;
    const unsigned level = (a >> 5) & 0x7;
    const unsigned long long size = static_cast<unsigned long long>((b >> 22) + 1) *
                                    (((b >> 12) & 0x3FF) + 1) * ((b & 0xFFF) + 1) * (c + 1ull);
    const char* kind = type == 1 ? "d" : type == 2 ? "i" : "";
    out << (any ? ", " : "") << "L" << level << kind << " " << size / 1024 << " KiB";
    any = true;
  }
  if (!any && amd && __get_cpuid(0x80000006u, &a, &b, &c, &d)) {
    unsigned l1a = 0, l1b = 0, l1c = 0, l1d = 0;
    if (__get_cpuid(0x80000005u, &l1a, &l1b, &l1c, &l1d))
      out << "L1d " << (l1c >> 24) << " KiB, L1i " << (l1d >> 24) << " KiB, ";
    out << "L2 " << (c >> 16) << " KiB, L3 " << (d >> 18) * 512 << " KiB";
    any = true;
  }
  return any ? out.str() : std::string("unknown");
}

std::string isa_description() {
  std::ostringstream out;
  __builtin_cpu_init();
  out << "CPU:";
  if (__builtin_cpu_supports("avx512f")) out << " AVX-512F";
  if (__builtin_cpu_supports("avx2")) out << " AVX2";
  if (__builtin_cpu_supports("fma")) out << " FMA";
  const char* compiled =
#if defined(__AVX512F__)
      "AVX-512F";
#elif defined(__AVX2__)
      "AVX2";
#elif defined(__AVX__)
      "AVX";
#else
      "SSE2";
#endif
  out << "; compiled for " << compiled;
  return out.str();
}

}  // namespace

const Machine& machine() {
  static const Machine m = [] {
    std::ostringstream build;
    build << "GCC " << __VERSION__;
#ifdef MCPC_BUILD_FLAGS
    build << ", " << MCPC_BUILD_FLAGS;
#endif
    return Machine{cpu_description(), cache_description(), isa_description(), build.str()};
  }();
  return m;
}

std::string machine_text() {
  const Machine& m = machine();
  std::ostringstream text;
  text << "machine: " << m.cpu << "; caches " << m.caches << "; " << m.isa << "; build " << m.build;
  return text.str();
}

std::string machine_json() {
  const Machine& m = machine();
  return nlohmann::json{{"cpu", m.cpu}, {"caches", m.caches}, {"isa", m.isa}, {"build", m.build}}
      .dump();
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');)
    if (!item.empty()) items.push_back(item);
  return items;
}

double percentile(std::vector<double>& samples, double fraction) {
  if (samples.empty()) return std::nan("");
  std::sort(samples.begin(), samples.end());
  const double position = fraction * static_cast<double>(samples.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const auto above = std::min(below + 1, samples.size() - 1);
  const double weight = position - static_cast<double>(below);
  return samples[below] * (1.0 - weight) + samples[above] * weight;
}

std::optional<int> parse_command_line(CLI::App& cli, int& argc, char** argv, bool benchmark_flags) {
  cli.allow_extras(benchmark_flags);
  if (const std::optional<int> done =
          mcpc::cli::parse(cli, std::vector<std::string>(argv + 1, argv + argc), cli.get_name()))
    return done;
  // What is left keeps its order; the pointers are argv's own, so they stay valid.
  const std::vector<std::string> left = cli.remaining();
  int kept = 1;
  for (int i = 1; i < argc && static_cast<std::size_t>(kept - 1) < left.size(); ++i)
    if (left[static_cast<std::size_t>(kept - 1)] == argv[i]) argv[kept++] = argv[i];
  argc = kept;
  return std::nullopt;
}

void add_summary_options(CLI::App& cli, bool& json, int& repetitions) {
  cli.add_flag("--json", json, "print the summary as one JSON object");
  cli.add_option("--repetitions", repetitions, "repetitions of each benchmark")
      ->check(mcpc::cli::positive)
      ->capture_default_str();
  cli.footer("Google Benchmark's --benchmark_* flags pass through (e.g. --benchmark_filter=RE).");
}

std::map<std::string, Summary> run_benchmarks(int argc, char** argv, int repetitions, bool quiet) {
  std::vector<char*> args(argv, argv + argc);
  std::string repetition_flag = "--benchmark_repetitions=" + std::to_string(repetitions);
  std::string no_aggregates = "--benchmark_report_aggregates_only=false";
  args.push_back(repetition_flag.data());
  args.push_back(no_aggregates.data());
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) {
    throw std::invalid_argument("unrecognised benchmark arguments");
  }
  CollectingReporter reporter(quiet);
  // The console table goes to stderr so that stdout carries only the summary.
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  std::map<std::string, Summary> summaries;
  for (auto& [name, samples] : reporter.samples()) {
    Summary summary;
    summary.repetitions = static_cast<int>(samples.size());
    summary.median_ns = percentile(samples, 0.5);
    summary.min_ns = samples.front();
    summary.max_ns = samples.back();
    summaries[name] = summary;
  }
  return summaries;
}

}  // namespace mcpc::bench
