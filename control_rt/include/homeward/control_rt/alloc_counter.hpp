#pragma once
// Heap allocation counting for the RT claims: a program that links homeward_alloc_counter gets
// malloc, calloc, realloc, free and the global operator new/delete interposed, and each thread
// counts its own allocations while counting is on. Used by the allocation test and
// homeward-rtbench; never linked into the flight binaries.

#include <cstdint>

namespace homeward::control::alloc_counter {

/// Starts counting on the calling thread (and resets its count).
void begin();
/// Stops counting on the calling thread and returns how many allocations it made.
uint64_t end();
/// True when the interposed allocator is linked in (otherwise counts are meaningless).
bool active();

}  // namespace homeward::control::alloc_counter
