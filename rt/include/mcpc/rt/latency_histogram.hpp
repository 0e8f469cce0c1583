// A latency histogram a real-time thread records into without allocating or waiting.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace mcpc::rt {

// Latency histogram that one thread records into and any thread summarizes: 0.25 µs bins up to
// 2 ms, one bin beyond, and the exact maximum. record() never allocates and never waits.
class LatencyHistogram {
 public:
  struct Summary {
    std::uint64_t count = 0;
    double p50_us = 0.0;  // upper edge of the bin holding the median (the maximum beyond 2 ms)
    double p99_us = 0.0;
    double max_us = 0.0;
  };

  void record(std::int64_t ns) noexcept;
  Summary summary() const;  // reads every bin: not for real-time threads

 private:
  static constexpr std::int64_t kBinNs = 250;
  static constexpr std::size_t kBins = 8192;  // the last one holds everything from 2.048 ms
  std::array<std::atomic<std::uint32_t>, kBins> bins_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::int64_t> max_ns_{0};
};

}  // namespace mcpc::rt
