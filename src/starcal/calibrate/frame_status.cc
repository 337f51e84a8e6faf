#include "starcal/calibrate/frame_status.h"

#include <array>
#include <utility>

namespace starcal::calibrate {

namespace {

constexpr std::array<std::pair<FrameStatus, const char*>, 5> kFrameStatusNames = {{
    {FrameStatus::kOk, "ok"},
    {FrameStatus::kRejected, "rejected"},
    {FrameStatus::kUnidentified, "unidentified"},
    {FrameStatus::kUnusable, "unusable"},
    {FrameStatus::kUnreadable, "unreadable"},
}};

}  // namespace

const char* FrameStatusName(FrameStatus status) {
  for (const auto& [s, name] : kFrameStatusNames)
    if (s == status) return name;
  return "unknown";
}

std::optional<FrameStatus> FrameStatusFromName(std::string_view name) {
  for (const auto& [s, n] : kFrameStatusNames)
    if (name == n) return s;
  return std::nullopt;
}

}  // namespace starcal::calibrate
