#pragma once
// The memory the system can give this process now.
#include <cstdint>
#include <optional>

namespace starcal {

// MemAvailable of /proc/meminfo (bytes): what can be allocated without swapping; nullopt where
// it cannot be read (not Linux).
std::optional<int64_t> AvailableMemoryBytes();

}  // namespace starcal
