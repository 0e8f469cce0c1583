// The bridge's log: one line per event on stderr, "[mcpc bridge <monotonic s>] text". Not for the
// servo thread (it takes a mutex and writes to a stream); the servo thread queues events instead.
#pragma once

#include <string_view>

namespace mcpc::dds {

void log_line(std::string_view text);

// Silences log_line (tests that expect many rejections, benchmarks).
void set_log_enabled(bool enabled);

}  // namespace mcpc::dds
