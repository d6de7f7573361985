#pragma once
// A wake-up from one thread to another waiting in poll(2): an eventfd. notify() is one
// non-blocking write(2) of a counter, no lock on the notifier's side: the control loop wakes
// the autopilot's I/O thread the moment it has written a setpoint, instead of that thread
// finding it at its next poll timeout (up to 2 ms later). The waiter polls fd() beside its
// device and calls drain() when it is readable.

namespace homeward {

class WakeSignal {
 public:
  WakeSignal();  // throws std::system_error when no eventfd can be made
  ~WakeSignal();
  WakeSignal(const WakeSignal&) = delete;
  WakeSignal& operator=(const WakeSignal&) = delete;

  void notify() noexcept;
  void drain() noexcept;
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace homeward
