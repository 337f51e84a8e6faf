#pragma once
// The memory the system can give this process now.
#include <cstdint>
#include <optional>

namespace starcal {

// MemAvailable of /proc/meminfo (bytes): what can be allocated without swapping; nullopt where
// it cannot be read (not Linux).
std::optional<int64_t> AvailableMemoryBytes();

// Returns the heap's free pages to the system (glibc's malloc_trim; nothing elsewhere). Memory
// freed in worker threads' arenas is otherwise kept by the process, where the main thread's next
// allocations cannot reuse it.
void ReturnFreedMemory();

}  // namespace starcal
