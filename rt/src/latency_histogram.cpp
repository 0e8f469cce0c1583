#include "mcpc/rt/latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace mcpc::rt {

void LatencyHistogram::record(std::int64_t ns) noexcept {
  const std::int64_t clamped = std::max<std::int64_t>(ns, 0);
  const auto bin = std::min(static_cast<std::size_t>(clamped / kBinNs), kBins - 1);
  bins_[bin].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  if (clamped > max_ns_.load(std::memory_order_relaxed)) {
    max_ns_.store(clamped, std::memory_order_relaxed);
  }
}

LatencyHistogram::Summary LatencyHistogram::summary() const {
  Summary s;
  s.count = count_.load(std::memory_order_relaxed);
  s.max_us = static_cast<double>(max_ns_.load(std::memory_order_relaxed)) * 1e-3;
  if (s.count == 0) return s;
  // The smallest bin whose cumulative count reaches fraction * count.
  const auto at = [&](double fraction) {
    const auto target =
        static_cast<std::uint64_t>(std::ceil(fraction * static_cast<double>(s.count)));
    std::uint64_t cumulative = 0;
    for (std::size_t bin = 0; bin + 1 < kBins; ++bin) {
      cumulative += bins_[bin].load(std::memory_order_relaxed);
      if (cumulative >= target) {
        return std::min(static_cast<double>((bin + 1) * kBinNs) * 1e-3, s.max_us);
      }
    }
    return s.max_us;
  };
  s.p50_us = at(0.5);
  s.p99_us = at(0.99);
  return s;
}

}  // namespace mcpc::rt
