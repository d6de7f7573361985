#pragma once
// The return checkpoint written off the frame thread: write_return_checkpoint flushes the file
// and the directory (fdatasync, rename, fsync), 50-500 ms on a companion's eMMC, and 0.5 s
// without a snapshot is HOLD. The frame thread posts the trunk (never blocks: the latest value
// wins); a thread of its own writes it. Stopping writes what was posted last.

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace homeward::perception {

class CheckpointWriter {
 public:
  explicit CheckpointWriter(std::string map_dir);
  ~CheckpointWriter();
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  /// The trunk to write next (replacing one not yet written).
  void post(uint64_t trunk);
  /// Checkpoints written, and those that failed (the disk), so far.
  uint64_t written() const;
  uint64_t failed() const;

 private:
  void run();

  const std::string map_dir_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<uint64_t> pending_;
  bool stop_ = false;
  uint64_t written_ = 0;
  uint64_t failed_ = 0;
  std::thread thread_;
};

}  // namespace homeward::perception
