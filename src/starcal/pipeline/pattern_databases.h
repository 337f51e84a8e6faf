#pragma once
// The lost-in-space pattern databases of a manifest's camera and the identification camera.
//
// With camera.focal_length_mm: one database for nominal +-10 % (or the file given by
// catalog.pattern_database / --pattern-database). Without it (a focal_length_range_mm or
// nothing: fields of view 2..60 deg across the width): one database per scale band
// (identify/pattern_bands.h). Either way built once and cached by content hash in the catalogue
// cache folder (catalog::DefaultCatalogCacheDir()), reused by later processes.
#include <string>
#include <vector>

#include "starcal/catalog/catalog.h"
#include "starcal/identify/lost_in_space.h"
#include "starcal/identify/pattern_database.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

// Databases in ascending pattern field, for identify::IdentifyLostInSpace.
struct LisDatabases {
  std::vector<identify::PatternDatabase> databases;
  std::vector<std::string> warnings;     // cache files rebuilt or not written, one line each
  int from_cache = 0;                    // how many were read from the cache
  std::vector<const identify::PatternDatabase*> View() const;
};

// The identification camera of the manifest: focal range = series::FocalSearchRangeMm.
identify::LisCamera LisCameraFor(const series::Manifest& manifest);

// The databases for `manifest`'s camera at `epoch_jyear` (of the first frame searched):
// `database_path` non-empty = that file (checked against the camera when f is given);
// cache_dir "" = catalog::DefaultCatalogCacheDir(), "-" = no cache.
LisDatabases PatternDatabasesFor(const series::Manifest& manifest, const catalog::Catalog& catalog,
                                 double epoch_jyear, const std::string& database_path,
                                 const std::string& cache_dir = "");

}  // namespace starcal::pipeline
