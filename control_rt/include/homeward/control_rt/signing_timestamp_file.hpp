#pragma once
// The ground link's signing timestamp across restarts. MAVLink signing ("Message Signing" in
// the developer guide) needs timestamps that never go back on a link, or the receiver rejects
// the stream as a replay; a companion computer without a real-time clock restarts its
// CLOCK_REALTIME near 1970, so the last timestamp is stored (every few seconds and on exit)
// and restored at start with a margin for the time it was down, as the guide advises.

#include <cstdint>
#include <optional>
#include <string>

namespace homeward::control {

/// The margin added to a restored timestamp: one minute of 10 us units, more than the store's
/// period, so that no timestamp sent before a crash is reused after it.
constexpr uint64_t kSigningRestoreMargin = 60ull * 100000ull;

/// The stored timestamp, or nullopt when the file does not exist. Throws std::runtime_error
/// naming the file when it exists but does not hold one (it is then left as it is).
std::optional<uint64_t> read_signing_timestamp(const std::string& path);

/// Stores the timestamp atomically (a temporary file beside it, flushed, then renamed), so a
/// crash mid-write leaves the previous value. Throws std::runtime_error naming the file.
void write_signing_timestamp(const std::string& path, uint64_t timestamp);

}  // namespace homeward::control
