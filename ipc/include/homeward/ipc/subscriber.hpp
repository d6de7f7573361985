#pragma once
// A typed iceoryx 2.0 subscriber for homeward's messages, with the two readings the processes
// need: queued (take: every message in order, for commands) and latest-value (take_latest: the
// newest message, for snapshots and state). Both are non-blocking and lock-free (iceoryx's
// take() pops a lock-free queue), so the RT loop may call them. Messages whose version field
// does not match this build are dropped and counted.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include <iceoryx_posh/popo/subscriber.hpp>

#include "homeward/common/clock.hpp"
#include "homeward/common/wait_until.hpp"
#include "homeward/ipc/messages.hpp"
#include "homeward/ipc/service_description.hpp"
#include "homeward/ipc/topics.hpp"
#include "homeward/ipc/tsan_handover.hpp"

namespace homeward::ipc {

struct SubscriberOptions {
  /// Messages held until taken (iceoryx allows up to 256).
  uint64_t queue_capacity = 16;
  /// Messages asked from the publisher's history on connection.
  uint64_t history = 0;
  /// A full queue blocks a publisher that allows it, instead of dropping the oldest message.
  bool block_publisher_when_full = false;
};

template <class T>
class Subscriber {
  static_assert(is_message_v<T>, "only homeward messages travel through iceoryx");

 public:
  explicit Subscriber(const Topic& topic, const SubscriberOptions& options = {}) {
    iox::popo::SubscriberOptions o;
    o.queueCapacity = options.queue_capacity;
    o.historyRequest = options.history;
    o.queueFullPolicy = options.block_publisher_when_full
                            ? iox::popo::QueueFullPolicy::BLOCK_PRODUCER
                            : iox::popo::QueueFullPolicy::DISCARD_OLDEST_DATA;
    subscriber_ = std::make_unique<iox::popo::Subscriber<T>>(to_service_description(topic), o);
  }

  /// Queued reading: calls visit(const T&) on the oldest unread message, in shared memory (no
  /// copy), then releases it. Returns false when there is nothing to read.
  template <class Visit>
  bool take(Visit&& visit) {
    for (;;) {
      auto taken = subscriber_->take();
      if (taken.has_error()) {
        return false;
      }
      const auto& sample = taken.value();
      tsan_acquire(sample.get());
      if (sample->version != T::kVersion) {
        rejected_.fetch_add(1, std::memory_order_relaxed);
        tsan_release(&tsan_pool_sync<T>);
        continue;
      }
      received_.fetch_add(1, std::memory_order_relaxed);
      visit(*sample);
      tsan_release(&tsan_pool_sync<T>);  // before the chunk goes back to the pool
      return true;
    }
  }

  /// Latest-value reading: drains the queue and copies the newest valid message into out.
  /// Returns false (out untouched) when nothing new arrived.
  bool take_latest(T& out) {
    std::optional<iox::popo::Sample<const T>> newest;
    for (;;) {
      auto taken = subscriber_->take();
      if (taken.has_error()) {
        break;
      }
      tsan_acquire(taken.value().get());
      if (taken.value()->version != T::kVersion) {
        rejected_.fetch_add(1, std::memory_order_relaxed);
        tsan_release(&tsan_pool_sync<T>);
        continue;
      }
      received_.fetch_add(1, std::memory_order_relaxed);
      tsan_release(&tsan_pool_sync<T>);  // the one dropped by the next line is read no more
      newest.reset();
      newest.emplace(std::move(taken.value()));
    }
    if (!newest) {
      return false;
    }
    out = **newest;
    tsan_release(&tsan_pool_sync<T>);
    return true;
  }

  bool subscribed() const {
    return subscriber_->getSubscriptionState() == iox::SubscribeState::SUBSCRIBED;
  }

  /// Polls until the subscription is established, or timeout_ns passes.
  bool wait_for_subscription(int64_t timeout_ns) const {
    return wait_until([this] { return subscribed(); }, timeout_ns);
  }

  /// True once if messages were dropped because the queue overflowed since the last call.
  bool missed_data() { return subscriber_->hasMissedData(); }
  uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  uint64_t rejected() const { return rejected_.load(std::memory_order_relaxed); }

  /// The iceoryx subscriber, for attaching to a WaitSet (see DataWaiter).
  iox::popo::Subscriber<T>& native() { return *subscriber_; }

 private:
  std::unique_ptr<iox::popo::Subscriber<T>> subscriber_;
  std::atomic<uint64_t> received_{0};
  std::atomic<uint64_t> rejected_{0};
};

}  // namespace homeward::ipc
