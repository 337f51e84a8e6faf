#include "starcal/pipeline/pattern_databases.h"

#include <cmath>

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/core/units.h"
#include "starcal/identify/pattern_bands.h"

namespace starcal::pipeline {

std::vector<const identify::PatternDatabase*> LisDatabases::View() const {
  std::vector<const identify::PatternDatabase*> view;
  for (const identify::PatternDatabase& db : databases) view.push_back(&db);
  return view;
}

identify::LisCamera LisCameraFor(const series::Manifest& m) {
  identify::LisCamera lc;
  lc.width_px = m.camera.width_px;
  lc.height_px = m.camera.height_px;
  lc.pixel_pitch_um = m.camera.pixel_pitch_um;
  lc.parity = m.camera.parity;
  if (m.camera.focal_length_mm) {
    lc.focal_length_mm = *m.camera.focal_length_mm;  // +-focal_tolerance (10 %)
  } else {
    const auto [lo, hi] = series::FocalSearchRangeMm(m.camera);
    lc.focal_min_mm = lo;
    lc.focal_max_mm = hi;
  }
  return lc;
}

LisDatabases PatternDatabasesFor(const series::Manifest& m, const catalog::Catalog& cat, double epoch_jyear,
                                 const std::string& database_path, const std::string& cache_dir_in) {
  LisDatabases out;
  const std::string cache_dir =
      cache_dir_in == "-" ? "" : (cache_dir_in.empty() ? catalog::DefaultCatalogCacheDir() : cache_dir_in);
  if (m.camera.focal_length_mm) {
    identify::PatternDatabaseOptions wanted = identify::PatternDatabaseOptionsForCamera(
        m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um, *m.camera.focal_length_mm, 0.1);
    wanted.epoch_jyear = epoch_jyear;
    if (database_path.empty()) {
      bool cached = false;
      out.databases.push_back(
          identify::LoadOrBuildPatternDatabase(cat.stars(), wanted, cache_dir, &out.warnings, &cached));
      out.from_cache += cached;
      return out;
    }
    identify::PatternDatabase db = identify::PatternDatabase::Load(database_path);
    const double have = db.options().pattern_fov_deg, need = wanted.pattern_fov_deg;
    if (have < need * 0.8 || have > need * 1.25)
      throw InputError(database_path,
                       fmt::format("built for a pattern field of {:.3f} deg; the camera of {} needs {:.3f} deg "
                                   "(rebuild with starcal catalog build)", have, m.path, need));
    out.databases.push_back(std::move(db));
    return out;
  }
  if (!database_path.empty()) {  // one database given for a searched focal length
    out.databases.push_back(identify::PatternDatabase::Load(database_path));
    return out;
  }
  const auto [f_lo_mm, f_hi_mm] = series::FocalSearchRangeMm(m.camera);
  const double half_short_mm = 0.5 * std::min(m.camera.width_px, m.camera.height_px) * m.camera.pixel_pitch_um * 1e-3;
  const double min_fov_deg = 2.0 * std::atan(half_short_mm / f_hi_mm) * kRadToDeg;
  const double max_fov_deg = 2.0 * std::atan(half_short_mm / f_lo_mm) * kRadToDeg;
  identify::PatternBandOptions bands;
  bands.epoch_jyear = std::round(epoch_jyear);  // one cache per year (proper motion < 5" in 0.5 yr)
  for (const identify::PatternDatabaseOptions& o :
       identify::PatternBandLadder(cat.stars(), min_fov_deg, max_fov_deg, bands)) {
    bool cached = false;
    out.databases.push_back(identify::LoadOrBuildPatternDatabase(cat.stars(), o, cache_dir, &out.warnings, &cached));
    out.from_cache += cached;
  }
  return out;
}

}  // namespace starcal::pipeline
