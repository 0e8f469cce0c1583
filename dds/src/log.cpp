#include "mcpc/dds/log.hpp"

#include <atomic>
#include <cstdio>
#include <mutex>

#include "mcpc/rt/clock.hpp"
#include "mcpc/rt/handoff.hpp"
#include "mcpc/rt/latency_histogram.hpp"
#include "mcpc/rt/thread.hpp"

namespace mcpc::dds {
namespace {
std::atomic<bool> log_enabled{true};
std::mutex log_mutex;
}  // namespace

void log_line(std::string_view text) {
  if (!log_enabled.load(std::memory_order_relaxed)) return;
  const double time_s = static_cast<double>(rt::monotonic_ns()) * 1e-9;
  const std::lock_guard lock(log_mutex);
  std::fprintf(stderr, "[mcpc bridge %.3f] %.*s\n", time_s, static_cast<int>(text.size()),
               text.data());
}

void set_log_enabled(bool enabled) {
  log_enabled.store(enabled, std::memory_order_relaxed);
}

}  // namespace mcpc::dds
