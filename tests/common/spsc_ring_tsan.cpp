// The SPSC ring's stress test under ThreadSanitizer (built with -fsanitize=thread). TSan reports
// any data race between producer and consumer and ends the run with exit code 66; this program
// also fails if an item is lost, reordered or torn.

#include <cstdio>

#include "spsc_stress.hpp"

int main() {
  const uint64_t count = 200'000;  // TSan slows the run by an order of magnitude
  const auto r4 = homeward::test::run_spsc_stress<4>(count);
  const auto r64 = homeward::test::run_spsc_stress<64>(count);
  const bool ok = r4.received == count && r4.out_of_order == 0 && r4.corrupt == 0 &&
                  r64.received == count && r64.out_of_order == 0 && r64.corrupt == 0;
  std::printf(
      "spsc_ring_tsan: %llu + %llu items, %llu + %llu out of order, %llu + %llu corrupt, "
      "%llu full retries: %s\n",
      static_cast<unsigned long long>(r4.received), static_cast<unsigned long long>(r64.received),
      static_cast<unsigned long long>(r4.out_of_order),
      static_cast<unsigned long long>(r64.out_of_order),
      static_cast<unsigned long long>(r4.corrupt), static_cast<unsigned long long>(r64.corrupt),
      static_cast<unsigned long long>(r4.full_retries + r64.full_retries), ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
