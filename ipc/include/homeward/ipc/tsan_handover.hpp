#pragma once
// The chunk hand-over told to ThreadSanitizer. iceoryx publishes a chunk by pushing its offset
// through a lock-free queue, and returns it to the pool the same way; the release and acquire
// that order the writer's fill before the reader's read (and the reader's read before the next
// writer's refill) are inside libiceoryx_posh, which Debian builds without TSan. So the two
// ends say it here, on the chunk's address: publish releases it, take acquires it; done
// reading releases it again, and a loan acquires it. Nothing without -fsanitize=thread.

#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace homeward::ipc {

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
