#include "homeward/common/realtime_thread.hpp"

#include <pthread.h>
#include <sched.h>

#include <cstring>

namespace homeward {

RealtimeGrant make_current_thread_realtime(int priority, int cpu) {
  RealtimeGrant g;
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    g.pinned = pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
    if (!g.pinned) {
      g.why_not += "cannot pin to CPU " + std::to_string(cpu) + "; ";
    }
  }
  if (priority > 0) {
    sched_param param{};
    param.sched_priority = priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    g.fifo = err == 0;
    if (!g.fifo) {
      g.why_not += std::string("no SCHED_FIFO ") + std::to_string(priority) + " (" +
                   std::strerror(err) + "); ";
    }
  }
  return g;
}

}  // namespace homeward
