#pragma once
// Pattern databases by scale band, and their on-disk cache.
//
// Identification with no (or a loose) focal length: one database per band of pattern fields
// D_k = kBandBaseFovDeg * band_ratio^k (deg, the short side of the image), each with the
// catalogue depth that puts about `stars_per_field` stars in an average field, so that a
// narrow band has faint enough stars and a wide band is not flooded. The pattern key is
// scale-free (edge ratios); the focal length enters through the largest edge angle and the
// verification (lost_in_space.h).
//
// Cache: a database is named by a content hash (XXH3 of the catalogue stars' bytes, the build
// options and the file format), written atomically, reused by later processes; a file that
// does not load (damaged, truncated, foreign) is rebuilt with a warning, never trusted.
#include <string>
#include <vector>

#include "starcal/catalog/star.h"
#include "starcal/identify/pattern_database.h"

namespace starcal::identify {

// Pattern field of band 0 (deg).
constexpr double kBandBaseFovDeg = 1.0;

// How the band ladder is chosen.
struct PatternBandOptions {
  double band_ratio = 1.5;           // pattern field of band k+1 / band k
  double stars_per_field = 30.0;     // catalogue depth: this many stars in an average field
  double max_lattice_spacing_deg = 1.44;  // field centres at most this far apart (caps the
                                          // pattern count of the narrow bands: <= 20,000 fields)
  double epoch_jyear = 2025.0;       // epoch of the star positions
  // True if usable; otherwise false with a one-line reason in *error.
  bool IsValid(std::string* error) const;
};

// Build options of the bands whose pattern fields cover short-side fields of view from
// min_short_fov_deg to max_short_fov_deg (deg): from the widest band not wider than the
// narrowest field, to the widest band not wider than the widest field. Ascending field.
std::vector<PatternDatabaseOptions> PatternBandLadder(
    const std::vector<catalog::CatalogStar>& stars, double min_short_fov_deg,
    double max_short_fov_deg, const PatternBandOptions& options = PatternBandOptions());

// Cache key (hex) of building `options` from `stars`: XXH3 of the stars' bytes, the options and
// the file format version.
std::string PatternDatabaseCacheKey(const std::vector<catalog::CatalogStar>& stars,
                                    const PatternDatabaseOptions& options);

// Path of the cache file of `key` in `cache_dir`.
std::string PatternDatabaseCachePath(const std::string& cache_dir, const std::string& key);

// The database of `options` from the cache in cache_dir (empty: build only, no cache), else
// built and saved there. A cache file that fails to load or holds other options is rebuilt,
// with a line in *warnings (may be null). *from_cache (may be null) says whether it was read.
PatternDatabase LoadOrBuildPatternDatabase(const std::vector<catalog::CatalogStar>& stars,
                                           const PatternDatabaseOptions& options,
                                           const std::string& cache_dir,
                                           std::vector<std::string>* warnings,
                                           bool* from_cache = nullptr);

}  // namespace starcal::identify
