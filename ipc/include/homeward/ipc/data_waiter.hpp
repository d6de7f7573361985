#pragma once
// Sleeps until a subscriber has data, through an iceoryx WaitSet (a futex-backed condition in
// shared memory): how perception waits for frames without polling. Not for the RT loop, which
// never blocks on its inputs.

#include <cstdint>
#include <stdexcept>

#include <iceoryx_posh/popo/wait_set.hpp>

#include "homeward/ipc/subscriber.hpp"

namespace homeward::ipc {

template <class T>
class DataWaiter {
 public:
  explicit DataWaiter(Subscriber<T>& subscriber) : subscriber_(subscriber) {
    bool attached = true;
    wait_set_.attachState(subscriber_.native(), iox::popo::SubscriberState::HAS_DATA)
        .or_else([&attached](auto) { attached = false; });
    if (!attached) {
      throw std::runtime_error("cannot attach a subscriber to an iceoryx WaitSet");
    }
  }
  ~DataWaiter() {
    wait_set_.detachState(subscriber_.native(), iox::popo::SubscriberState::HAS_DATA);
  }
  DataWaiter(const DataWaiter&) = delete;
  DataWaiter& operator=(const DataWaiter&) = delete;

  /// Returns true when data is waiting, false when timeout_ns passed first.
  bool wait(int64_t timeout_ns) {
    auto notifications = wait_set_.timedWait(iox::units::Duration::fromNanoseconds(
        static_cast<unsigned long long>(timeout_ns < 0 ? 0 : timeout_ns)));
    return !notifications.empty();
  }

 private:
  Subscriber<T>& subscriber_;
  iox::popo::WaitSet<1> wait_set_;
};

}  // namespace homeward::ipc
