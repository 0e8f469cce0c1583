#include "bench_support.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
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

double percentile(std::vector<double>& samples, double fraction) {
  if (samples.empty()) return std::nan("");
  std::sort(samples.begin(), samples.end());
  const double position = fraction * static_cast<double>(samples.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const auto above = std::min(below + 1, samples.size() - 1);
  const double weight = position - static_cast<double>(below);
  return samples[below] * (1.0 - weight) + samples[above] * weight;
}

bool take_flag(int& argc, char** argv, std::string_view flag) {
  for (int i = 1; i < argc; ++i) {
    if (flag == argv[i]) {
      for (int j = i; j + 1 < argc; ++j) argv[j] = argv[j + 1];
      --argc;
      return true;
    }
  }
  return false;
}

std::string take_option(int& argc, char** argv, std::string_view name, std::string fallback) {
  const std::string prefix = std::string(name) + "=";
  for (int i = 1; i < argc; ++i) {
    std::string_view arg = argv[i];
    int consumed = 0;
    std::string value;
    if (arg.starts_with(prefix)) {
      value = std::string(arg.substr(prefix.size()));
      consumed = 1;
    } else if (arg == name) {
      if (i + 1 >= argc) throw std::invalid_argument(std::string(name) + " needs a value");
      value = argv[i + 1];
      consumed = 2;
    }
    if (consumed > 0) {
      for (int j = i; j + consumed < argc; ++j) argv[j] = argv[j + consumed];
      argc -= consumed;
      return value;
    }
  }
  return fallback;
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
