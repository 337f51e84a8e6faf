#include "starcal/series/manifest_keys.h"

#include <algorithm>

#include <fmt/format.h>

#include "starcal/core/error.h"

namespace starcal::series {

const std::vector<std::string>& AllowedManifestKeys(ManifestObject object) {
  // provenance_note: free text, written by scripts/real_tetra3_manifest.py.
  static const std::vector<std::string> kTop = {"camera", "site", "catalog", "frames", "velocity_km_s",
                                                "provenance_note"};
  static const std::vector<std::string> kCamera = {"width_px", "height_px", "pixel_pitch_um", "focal_length_mm",
                                                   "parity", "focal_length_range_mm", "bad_pixel_mask",
                                                   "dark_frame", "channel"};
  static const std::vector<std::string> kSite = {"latitude_deg", "longitude_deg", "height_m", "pressure_hpa",
                                                 "temperature_c", "relative_humidity", "wavelength_um"};
  // pattern_database: read by pipeline/identify_frames.cc (written by the tetra3 script).
  static const std::vector<std::string> kCatalog = {"path", "format", "join_path", "max_magnitude",
                                                    "pattern_database"};
  static const std::vector<std::string> kFrame = {"id", "series", "time_utc", "exposure_ms", "temperatures_c",
                                                  "platform_angle_deg", "pointing_hint", "velocity_km_s",
                                                  "image", "detections"};
  static const std::vector<std::string> kPointingHint = {"ra_deg", "dec_deg", "roll_deg"};
  switch (object) {
    case ManifestObject::kTop: return kTop;
    case ManifestObject::kCamera: return kCamera;
    case ManifestObject::kSite: return kSite;
    case ManifestObject::kCatalog: return kCatalog;
    case ManifestObject::kFrame: return kFrame;
    case ManifestObject::kPointingHint: return kPointingHint;
  }
  return kTop;
}

namespace {

// Levenshtein distance (insertions, deletions, substitutions), for "did you mean".
size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

void CheckManifestKeys(const nlohmann::json& object, ManifestObject kind, const std::string& where,
                       const std::string& source, bool lenient, std::vector<std::string>* warnings) {
  if (!object.is_object()) return;
  const std::vector<std::string>& allowed = AllowedManifestKeys(kind);
  for (auto it = object.begin(); it != object.end(); ++it) {
    const std::string& key = it.key();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string closest;
    size_t best = key.size() / 3 + 2;  // suggest only close spellings
    for (const std::string& candidate : allowed) {
      const size_t d = EditDistance(key, candidate);
      if (d < best) best = d, closest = candidate;
    }
    const std::string problem = fmt::format("{}{}: unknown key{}", where, key,
                                            closest.empty() ? "" : " (did you mean '" + closest + "'?)");
    if (!lenient) throw InputError(source, problem);
    if (warnings) warnings->push_back(source + ": " + problem + " (ignored: --lenient)");
  }
}

}  // namespace starcal::series
