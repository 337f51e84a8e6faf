#pragma once
// Spatial index of unit vectors on the sphere for cone queries: declination bands of equal
// width, each sorted by right ascension; a query scans the bands it overlaps over the RA
// interval that can hold the cone and keeps the vectors within the radius.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace starcal::catalog {

class SkyIndex {
 public:
  SkyIndex() = default;
  // Indexes `units` (unit vectors, any common frame, e.g. ICRS). `band_width_rad` is the
  // declination width of a band (default 1 deg). A non-finite vector is indexed but never
  // returned by a query.
  explicit SkyIndex(const std::vector<Eigen::Vector3d>& units, double band_width_rad = 0.0174533);

  // Indices (into the vector given at construction), ascending, of every vector whose angle
  // to `center` (same frame; normalised here) is <= radius_rad. Empty for radius_rad < 0 (or
  // NaN) and for a zero or non-finite center.
  std::vector<uint32_t> QueryCone(const Eigen::Vector3d& center, double radius_rad) const;

  size_t size() const { return sorted_index_.size(); }

 private:
  // Appends hits of band `band` with RA in [ra_low, ra_high] (0 <= ra_low <= ra_high < 2 pi).
  void ScanBand(size_t band, double ra_low, double ra_high, const Eigen::Vector3d& center,
                double cos_radius, std::vector<uint32_t>* hits) const;

  double band_width_rad_ = 0.0;
  size_t num_bands_ = 0;
  std::vector<uint32_t> band_begin_;   // num_bands_ + 1 offsets into the sorted arrays
  std::vector<double> sorted_ra_rad_;  // RA of each entry, ascending within its band
  std::vector<Eigen::Vector3d> sorted_units_;
  std::vector<uint32_t> sorted_index_;  // original index of each entry
};

}  // namespace starcal::catalog
