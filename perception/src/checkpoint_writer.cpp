#include "homeward/perception/checkpoint_writer.hpp"

#include <spdlog/spdlog.h>

#include "homeward/perception/return_checkpoint.hpp"

namespace homeward::perception {

CheckpointWriter::CheckpointWriter(std::string map_dir)
    : map_dir_(std::move(map_dir)), thread_([this] { run(); }) {}

CheckpointWriter::~CheckpointWriter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void CheckpointWriter::post(uint64_t trunk) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = trunk;
  }
  wake_.notify_one();
}

uint64_t CheckpointWriter::written() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return written_;
}

uint64_t CheckpointWriter::failed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failed_;
}

void CheckpointWriter::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || pending_.has_value(); });
    if (!pending_) {
      return;  // stopped with nothing left to write
    }
    const uint64_t trunk = *pending_;
    pending_.reset();
    lock.unlock();
    const bool ok = write_return_checkpoint(map_dir_, trunk);
    lock.lock();
    if (ok) {
      ++written_;
    } else if (failed_++ == 0) {
      spdlog::warn(
          "perception: the return checkpoint cannot be written in {}; a restart will "
          "search the whole route",
          map_dir_);
    }
  }
}

}  // namespace homeward::perception
