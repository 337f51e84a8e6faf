#include "starcal/identify/pattern_bands.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/file_checksum.h"
#include "starcal/core/units.h"

namespace starcal::identify {
namespace {

// Solid angle (sr) of a cone of full opening `fov_deg`.
double ConeSolidAngleSr(double fov_deg) { return 2.0 * kPi * (1.0 - std::cos(0.5 * fov_deg * kDegToRad)); }

// Bumped whenever PatternDatabase::Save's layout or BuildPatternDatabase's method changes.
constexpr int kPatternCacheVersion = 2;

}  // namespace

bool PatternBandOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(band_ratio >= 1.1 && band_ratio <= 3.0)) return fail("band_ratio must be in [1.1, 3]");
  if (!(stars_per_field >= 8.0 && stars_per_field <= 1000.0))
    return fail("stars_per_field must be in [8, 1000]");
  if (!(max_lattice_spacing_deg > 0.0 && max_lattice_spacing_deg <= 10.0))
    return fail("max_lattice_spacing_deg must be in (0, 10]");
  if (!std::isfinite(epoch_jyear)) return fail("epoch_jyear must be finite");
  return true;
}

std::vector<PatternDatabaseOptions> PatternBandLadder(const std::vector<catalog::CatalogStar>& stars,
                                                      double min_short_fov_deg, double max_short_fov_deg,
                                                      const PatternBandOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("pattern bands: " + why);
  if (!(min_short_fov_deg > 0.0 && max_short_fov_deg >= min_short_fov_deg && max_short_fov_deg < 180.0))
    throw OptionsError(fmt::format("pattern bands: field of view range [{}, {}] deg is not usable",
                                   min_short_fov_deg, max_short_fov_deg));
  std::vector<float> mags;
  mags.reserve(stars.size());
  for (const catalog::CatalogStar& s : stars) mags.push_back(s.v_mag);
  std::sort(mags.begin(), mags.end());
  if (mags.size() < static_cast<size_t>(kPatternStars))
    throw SolveError("pattern bands: fewer than 4 catalogue stars");
  auto band_fov = [&](int k) { return kBandBaseFovDeg * std::pow(options.band_ratio, k); };
  int first = 0;
  while (band_fov(first + 1) <= min_short_fov_deg) ++first;
  int last = first;
  while (band_fov(last + 1) <= max_short_fov_deg) ++last;
  std::vector<PatternDatabaseOptions> ladder;
  for (int k = first; k <= last; ++k) {
    PatternDatabaseOptions o;
    o.pattern_fov_deg = std::min(90.0, band_fov(k));
    // Catalogue depth: the magnitude of the star ranked stars_per_field * (sky / field).
    const double rank = options.stars_per_field * 4.0 * kPi / ConeSolidAngleSr(o.pattern_fov_deg);
    const size_t index = static_cast<size_t>(std::min<double>(rank, mags.size() - 1));
    o.max_magnitude = mags[index];
    o.lattice_spacing_fraction =
        std::clamp(options.max_lattice_spacing_deg / o.pattern_fov_deg, 0.25, 0.6);
    o.min_separation_deg = o.pattern_fov_deg / 150.0;  // ~5 px on a 768 px short side
    o.epoch_jyear = options.epoch_jyear;
    ladder.push_back(o);
  }
  return ladder;
}

std::string PatternDatabaseCacheKey(const std::vector<catalog::CatalogStar>& stars,
                                    const PatternDatabaseOptions& o) {
  std::string bytes = fmt::format("starcal-pattern-cache v{}|{:.17g}|{:.17g}|{}|{:.17g}|{:.17g}|{:.17g}|{:.17g}|",
                                  kPatternCacheVersion, o.pattern_fov_deg, o.max_magnitude,
                                  o.pattern_stars_per_field, o.lattice_spacing_fraction,
                                  o.min_separation_deg, o.ratio_bin_width, o.epoch_jyear);
  bytes.reserve(bytes.size() + stars.size() * 64);
  for (const catalog::CatalogStar& s : stars) {
    for (double v : {s.ra_rad, s.dec_rad, s.epoch_jyear, s.pm_ra_cosdec_mas_yr, s.pm_dec_mas_yr})
      bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
    bytes.append(reinterpret_cast<const char*>(&s.v_mag), sizeof s.v_mag);
    bytes.append(reinterpret_cast<const char*>(&s.id), sizeof s.id);
  }
  const std::string sum = BytesChecksum(bytes);  // "xxh3_64:<hex>"
  return sum.substr(sum.find(':') + 1);
}

std::string PatternDatabaseCachePath(const std::string& cache_dir, const std::string& key) {
  std::string dir = cache_dir;
  if (!dir.empty() && dir.back() != '/') dir += '/';
  return dir + "patterns-" + key + ".lisdb";
}

PatternDatabase LoadOrBuildPatternDatabase(const std::vector<catalog::CatalogStar>& stars,
                                           const PatternDatabaseOptions& options,
                                           const std::string& cache_dir,
                                           std::vector<std::string>* warnings, bool* from_cache) {
  if (from_cache) *from_cache = false;
  if (cache_dir.empty()) return BuildPatternDatabase(stars, options);
  const std::string path = PatternDatabaseCachePath(cache_dir, PatternDatabaseCacheKey(stars, options));
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) {
    try {
      PatternDatabase db = PatternDatabase::Load(path);
      const PatternDatabaseOptions& have = db.options();
      if (have.pattern_fov_deg == options.pattern_fov_deg && have.max_magnitude == options.max_magnitude &&
          have.pattern_stars_per_field == options.pattern_stars_per_field &&
          have.lattice_spacing_fraction == options.lattice_spacing_fraction &&
          have.min_separation_deg == options.min_separation_deg &&
          have.ratio_bin_width == options.ratio_bin_width && have.epoch_jyear == options.epoch_jyear) {
        if (from_cache) *from_cache = true;
        return db;
      }
      if (warnings) warnings->push_back(path + ": cached pattern database holds other options; rebuilt");
    } catch (const Error& e) {
      if (warnings) warnings->push_back(std::string(e.what()) + "; cached pattern database rebuilt");
    }
  }
  PatternDatabase db = BuildPatternDatabase(stars, options);
  try {
    MakeDirectories(cache_dir);
    db.Save(path);
  } catch (const Error& e) {
    if (warnings) warnings->push_back(std::string("pattern database not cached: ") + e.what());
  }
  return db;
}

}  // namespace starcal::identify
