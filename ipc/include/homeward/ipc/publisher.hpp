#pragma once
// A typed iceoryx 2.0 publisher for homeward's messages. Messages are written in place in the
// shared-memory chunk that subscribers will read (zero-copy): publish() hands the loaned chunk
// to a callback that fills it.
//
// Never call from the RT loop: iceoryx 2.0's publish path takes a mutex without priority
// inheritance (DESIGN.md); the loop hands messages to a helper thread through an SpscRing.

#include <atomic>
#include <cstdint>
#include <memory>
#include <type_traits>

#include <iceoryx_posh/popo/publisher.hpp>

#include "homeward/common/clock.hpp"
#include "homeward/common/wait_until.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/service_description.hpp"
#include "homeward/ipc/topics.hpp"
#include "homeward/ipc/tsan_handover.hpp"

namespace homeward::ipc {

struct PublisherOptions {
  /// Messages kept for late subscribers that ask for history (iceoryx allows up to 16).
  uint64_t history = 0;
  /// When a subscriber that asked to block publishers has a full queue, wait for it instead of
  /// dropping its oldest message. For commands, where nothing may be lost.
  bool wait_for_slow_subscribers = false;
};

template <class T>
class Publisher {
  static_assert(is_message_v<T>, "only homeward messages travel through iceoryx");

 public:
  explicit Publisher(const Topic& topic, const PublisherOptions& options = {}) {
    iox::popo::PublisherOptions o;
    o.historyCapacity = options.history;
    o.subscriberTooSlowPolicy = options.wait_for_slow_subscribers
                                    ? iox::popo::ConsumerTooSlowPolicy::WAIT_FOR_CONSUMER
                                    : iox::popo::ConsumerTooSlowPolicy::DISCARD_OLDEST_DATA;
    publisher_ = std::make_unique<iox::popo::Publisher<T>>(to_service_description(topic), o);
  }

  /// Loans a chunk, lets fill(T&) write the message in place, and publishes it. The chunk
  /// arrives constructed by T's default constructor (StereoFrame's leaves its pixels alone).
  /// A fill that returns bool can decline (false): the chunk goes back unpublished.
  /// Returns false when nothing was published; a pool with no free chunk is also counted.
  template <class Fill>
  bool publish(Fill&& fill) {
    tsan_acquire(&tsan_pool_sync<T>);  // the chunk's last reader is done with it
    auto loaned = publisher_->loan();
    if (loaned.has_error()) {
      loan_failures_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    auto& sample = loaned.value();
    if constexpr (std::is_same_v<decltype(fill(*sample)), bool>) {
      if (!fill(*sample)) {
        return false;
      }
    } else {
      fill(*sample);
    }
    sample->version = T::kVersion;
    tsan_release(sample.get());
    sample.publish();
    published_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  bool publish_copy(const T& value) {
    return publish([&value](T& chunk) { chunk = value; });
  }

  bool has_subscribers() const { return publisher_->hasSubscribers(); }

  /// Polls until a subscriber is connected, or timeout_ns passes. What is published before a
  /// subscriber is connected is lost unless both sides use history.
  bool wait_for_subscribers(int64_t timeout_ns) const {
    return wait_until([this] { return has_subscribers(); }, timeout_ns);
  }

  uint64_t published() const { return published_.load(std::memory_order_relaxed); }
  uint64_t loan_failures() const { return loan_failures_.load(std::memory_order_relaxed); }

 private:
  std::unique_ptr<iox::popo::Publisher<T>> publisher_;
  std::atomic<uint64_t> published_{0};
  std::atomic<uint64_t> loan_failures_{0};
};

}  // namespace homeward::ipc
