#pragma once
// What became of a frame (FrameReport::status). Typed inside the library; the names below are
// the only place its text is spelled (frames.csv, the run cache, messages, the Python module).
#include <optional>
#include <string_view>

namespace starcal::calibrate {

enum class FrameStatus {
  kOk,            // identified (and, after calibration, used by the fit)
  kRejected,      // identified, but left out of the fit (minority parity, fit outlier)
  kUnidentified,  // stars found, no identification
  kUnusable,      // image read, no usable stars
  kUnreadable,    // image or detections could not be read, or do not fit the manifest
};

// "ok", "rejected", "unidentified", "unusable", "unreadable".
const char* FrameStatusName(FrameStatus status);
// Inverse of FrameStatusName; nullopt for any other text.
std::optional<FrameStatus> FrameStatusFromName(std::string_view name);

}  // namespace starcal::calibrate
