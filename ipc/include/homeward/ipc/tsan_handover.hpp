#pragma once
// The chunk hand-over told to ThreadSanitizer. iceoryx publishes a chunk by pushing its offset
// through a lock-free queue, and returns it to the pool the same way; the release and acquire
// that order the writer's fill before the reader's read (and the reader's read before the next
// writer's refill) are inside libiceoryx_posh, which Debian builds without TSan. So the two
// ends say it here: publish releases the chunk's address and take acquires it; a reader done
// with a chunk releases its message type's pool sync point, and a loan acquires that before it
// asks (iceoryx constructs the message inside loan(), before its address is the caller's).
// Nothing without -fsanitize=thread.

#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace homeward::ipc {

/// The pool's sync point for message type T (its address is what counts).
template <class T>
inline char tsan_pool_sync = 0;

inline void tsan_release(const void* chunk) {
#if defined(__SANITIZE_THREAD__)
  __tsan_release(const_cast<void*>(chunk));
#else
  (void)chunk;
#endif
}

inline void tsan_acquire(const void* chunk) {
#if defined(__SANITIZE_THREAD__)
  __tsan_acquire(const_cast<void*>(chunk));
#else
  (void)chunk;
#endif
}

}  // namespace homeward::ipc
