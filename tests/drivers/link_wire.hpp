#pragma once
// An AutopilotLink wired to a fake autopilot, stepped every 2 ms: the fake streams what it
// sends unasked (stream), answers what the link produced (take), and the link reads its
// answers back. The fake decides what a firmware would do; the wire is the same for all.

#include <cstdint>
#include <vector>

#include "homeward/common/clock.hpp"
#include "homeward/drivers/autopilot/autopilot_link.hpp"
#include "homeward/drivers/mavlink/frame.hpp"

namespace homeward::test {

/// One message framed by a fake autopilot's encoder, appended to what it sends back.
template <class M>
void append_frame(drivers::mavlink::Encoder& encoder, const M& m, std::vector<uint8_t>& out) {
  uint8_t buf[drivers::mavlink::kMaxFrameLength];
  const std::size_t n = encoder.encode(m, buf);
  out.insert(out.end(), buf, buf + n);
}

template <class FakeAutopilot>
struct LinkWire {
  explicit LinkWire(const drivers::AutopilotConfig& config = {}) : link(config) {}

  drivers::AutopilotLink link;
  FakeAutopilot ap;
  drivers::mavlink::Parser parser;
  int64_t t = 0;

  void run_until(int64_t until_ns) {
    uint8_t out[drivers::AutopilotLink::kOutputCapacity];
    std::vector<uint8_t> back;
    for (; t < until_ns; t += 2 * kNsPerMs) {
      back.clear();
      ap.stream(t, back);
      const std::size_t n = link.produce(t, out);
      ap.take(out, n, back);
      parser.push(back.data(), back.size());
      drivers::mavlink::Frame f;
      while (parser.next(f)) {
        link.on_frame(f, t);
      }
    }
  }
};

}  // namespace homeward::test
