#pragma once
// The firmware instance a SITL run takes (its ports are a base + a multiple of it): the
// configured one, else one from the process id, moved on while `open` (which claims the
// instance's port, a socket bound) throws, so that parallel runs (ctest -j) take different ones.

#include <unistd.h>

namespace homeward::hil {

template <class Open>
int claim_free_instance(int configured, Open&& open) {
  int instance = configured >= 0 ? configured : 1 + getpid() % 150;
  for (int tries = 0;; ++tries) {
    try {
      open(instance);
      return instance;
    } catch (...) {
      if (configured >= 0 || tries > 20) {
        throw;  // the configured instance is taken, or every one tried was
      }
      instance = 1 + (instance + 7) % 150;
    }
  }
}

}  // namespace homeward::hil
