// libFuzzer target: arbitrary bytes into the MAVLink parser, with and without signing, in
// arbitrary chunk sizes; every accepted frame is decoded as every known message. AddressSanitizer
// catches any read or write out of bounds.

#include <cstddef>
#include <cstdint>

#include "homeward/drivers/mavlink/frame.hpp"
#include "homeward/drivers/mavlink/messages.hpp"

using namespace homeward::drivers::mavlink;

namespace {
uint64_t fixed_now() { return 1000; }

template <class M>
void decode_as(const Frame& f) {
  M m;
  unpack(f.payload.data(), f.len, m);
  volatile uint8_t sink = reinterpret_cast<const volatile uint8_t*>(&m)[0];
  (void)sink;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) {
    return 0;
  }
  Parser plain;
  Parser signed_parser;
  SecretKey key{};
  key[0] = data[0];
  signed_parser.enable_signing(key, (data[0] & 1) != 0);
  signed_parser.set_local_timestamp_source(&fixed_now);
  const size_t chunk = 1 + data[0] % 64;
  for (size_t offset = 1; offset < size;) {
    const size_t n = size - offset < chunk ? size - offset : chunk;
    for (Parser* p : {&plain, &signed_parser}) {
      size_t taken = 0;
      while (taken < n) {
        taken += p->push(data + offset + taken, n - taken);
        Frame f;
        while (p->next(f)) {
          std::apply([&f](auto... m) { (decode_as<decltype(m)>(f), ...); }, AllMessages{});
        }
      }
    }
    offset += n;
  }
  return 0;
}
