#include "starcal/catalog/sky_index.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "starcal/core/units.h"

namespace starcal::catalog {

namespace {

double RightAscension(const Eigen::Vector3d& u) {
  double ra = std::atan2(u.y(), u.x());
  if (ra < 0.0) ra += 2.0 * kPi;
  if (ra >= 2.0 * kPi) ra = 0.0;
  return ra;
}

double Declination(const Eigen::Vector3d& u) { return std::atan2(u.z(), std::hypot(u.x(), u.y())); }

}  // namespace

SkyIndex::SkyIndex(const std::vector<Eigen::Vector3d>& units, double band_width_rad) {
  num_bands_ = std::max<size_t>(1, static_cast<size_t>(std::ceil(kPi / band_width_rad)));
  band_width_rad_ = kPi / num_bands_;
  const size_t n = units.size();
  std::vector<uint32_t> band_of(n);
  std::vector<double> ra(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d u = units[i].normalized();
    const double band = std::floor((Declination(u) + kPi / 2) / band_width_rad_);
    if (!std::isfinite(band) || !std::isfinite(RightAscension(u))) {
      ra[i] = 0.0;  // a non-finite vector: band 0, never within a cone (its dot is NaN)
      band_of[i] = 0;
      continue;
    }
    ra[i] = RightAscension(u);
    band_of[i] = static_cast<uint32_t>(std::clamp(band, 0.0, double(num_bands_ - 1)));
  }
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    if (band_of[a] != band_of[b]) return band_of[a] < band_of[b];
    if (ra[a] != ra[b]) return ra[a] < ra[b];
    return a < b;
  });
  band_begin_.assign(num_bands_ + 1, 0);
  for (size_t i = 0; i < n; ++i) ++band_begin_[band_of[i] + 1];
  for (size_t b = 0; b < num_bands_; ++b) band_begin_[b + 1] += band_begin_[b];
  sorted_ra_rad_.resize(n);
  sorted_units_.resize(n);
  sorted_index_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    sorted_index_[k] = order[k];
    sorted_ra_rad_[k] = ra[order[k]];
    sorted_units_[k] = units[order[k]].normalized();
  }
}

void SkyIndex::ScanBand(size_t band, double ra_low, double ra_high, const Eigen::Vector3d& center,
                        double cos_radius, std::vector<uint32_t>* hits) const {
  const auto begin = sorted_ra_rad_.begin() + band_begin_[band];
  const auto end = sorted_ra_rad_.begin() + band_begin_[band + 1];
  auto it = std::lower_bound(begin, end, ra_low);
  for (; it != end && *it <= ra_high; ++it) {
    const size_t k = static_cast<size_t>(it - sorted_ra_rad_.begin());
    if (sorted_units_[k].dot(center) >= cos_radius) hits->push_back(sorted_index_[k]);
  }
}

std::vector<uint32_t> SkyIndex::QueryCone(const Eigen::Vector3d& center_in,
                                          double radius_rad) const {
  std::vector<uint32_t> hits;
  if (!(radius_rad >= 0.0) || num_bands_ == 0 || !center_in.allFinite() || center_in.norm() == 0.0) return hits;
  const Eigen::Vector3d center = center_in.normalized();
  // Small margin so vectors exactly on the rim are not lost to rounding in the band limits.
  const double margin = 1e-9;
  const double cos_radius = radius_rad >= kPi ? -2.0 : std::cos(radius_rad);
  const double dec0 = Declination(center);
  const double ra0 = RightAscension(center);
  const double dec_low = dec0 - radius_rad - margin;
  const double dec_high = dec0 + radius_rad + margin;
  const bool covers_pole = dec_high >= kPi / 2 || dec_low <= -kPi / 2;
  // Largest RA half-width of a cone not covering a pole: asin(sin r / cos dec0).
  double half_width = kPi;
  if (!covers_pole) {
    const double s = std::sin(radius_rad) / std::cos(dec0);
    half_width = s >= 1.0 ? kPi : std::asin(s) + margin;
  }
  const auto band_of = [&](double dec) {
    const double b = std::floor((dec + kPi / 2) / band_width_rad_);
    return static_cast<size_t>(std::clamp(b, 0.0, double(num_bands_ - 1)));
  };
  const size_t first_band = band_of(std::max(dec_low, -kPi / 2));
  const size_t last_band = band_of(std::min(dec_high, kPi / 2));
  for (size_t band = first_band; band <= last_band; ++band) {
    if (half_width >= kPi) {
      ScanBand(band, 0.0, 2.0 * kPi, center, cos_radius, &hits);
      continue;
    }
    const double low = ra0 - half_width;
    const double high = ra0 + half_width;
    if (low < 0.0) {
      ScanBand(band, 0.0, high, center, cos_radius, &hits);
      ScanBand(band, low + 2.0 * kPi, 2.0 * kPi, center, cos_radius, &hits);
    } else if (high >= 2.0 * kPi) {
      ScanBand(band, low, 2.0 * kPi, center, cos_radius, &hits);
      ScanBand(band, 0.0, high - 2.0 * kPi, center, cos_radius, &hits);
    } else {
      ScanBand(band, low, high, center, cos_radius, &hits);
    }
  }
  std::sort(hits.begin(), hits.end());
  return hits;
}

}  // namespace starcal::catalog
