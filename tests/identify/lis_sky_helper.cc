#include "lis_sky_helper.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "starcal/catalog/catalog.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/identify/pattern_database.h"

namespace starcal::identify::testing {

std::string HipMainPath() {
  const std::string path = std::string(STARCAL_SHARED_DIR) + "/data/catalog/hip_main_v6.6.dat.gz";
  std::ifstream probe(path);
  return probe ? path : std::string();
}

std::vector<catalog::CatalogStar> ReadHipMain(const std::string& path) {
  gzFile file = gzopen(path.c_str(), "rb");
  if (!file) throw std::runtime_error(path + ": cannot open");
  std::vector<catalog::CatalogStar> stars;
  char line[4096];
  while (gzgets(file, line, sizeof(line))) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, '|')) fields.push_back(field);
    // I/239 fields: 1 HIP, 5 Vmag, 8 RAdeg, 9 DEdeg, 12 pmRA, 13 pmDE (0-based).
    if (fields.size() < 14 || fields[8].find_first_not_of(' ') == std::string::npos) continue;
    catalog::CatalogStar s;
    s.id = static_cast<uint32_t>(std::strtoul(fields[1].c_str(), nullptr, 10));
    s.v_mag = std::strtof(fields[5].c_str(), nullptr);
    s.ra_rad = std::strtod(fields[8].c_str(), nullptr) * kDegToRad;
    s.dec_rad = std::strtod(fields[9].c_str(), nullptr) * kDegToRad;
    s.pm_ra_cosdec_mas_yr = std::strtod(fields[12].c_str(), nullptr);
    s.pm_dec_mas_yr = std::strtod(fields[13].c_str(), nullptr);
    s.epoch_jyear = 1991.25;
    stars.push_back(s);
  }
  gzclose(file);
  return stars;
}

std::vector<catalog::CatalogStar> StellariumStars(double max_magnitude, bool all_records) {
  const std::string folder = STARCAL_DEFAULT_STELLARIUM_DIR;
  if (!std::ifstream(folder + "/stars_0_0v0_8.cat")) return {};
  catalog::CatalogOptions options;
  options.path = folder;
  options.max_magnitude = max_magnitude;
  options.include_unidentified = all_records;
  options.include_multiple = all_records;
  options.cache_dir = std::string(STARCAL_BINARY_DIR) + "/catalog-cache";
  return catalog::Catalog::Load(options).stars();
}

std::vector<catalog::CatalogStar> RandomUniformSky(int count, double max_magnitude, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<catalog::CatalogStar> stars(count);
  for (int i = 0; i < count; ++i) {
    catalog::CatalogStar& s = stars[i];
    s.id = static_cast<uint32_t>(i + 1);
    s.ra_rad = 2.0 * kPi * uniform(rng);
    s.dec_rad = std::asin(2.0 * uniform(rng) - 1.0);
    // N(<m) ~ 10^(0.5 m): invert the cumulative over [max - 6, max].
    const double lo = std::pow(10.0, 0.5 * (max_magnitude - 6.0));
    const double hi = std::pow(10.0, 0.5 * max_magnitude);
    s.v_mag = static_cast<float>(2.0 * std::log10(lo + (hi - lo) * uniform(rng)));
  }
  return stars;
}

Eigen::Quaterniond RandomAttitude(std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Quaterniond q(normal(*rng), normal(*rng), normal(*rng), normal(*rng));
  return q.normalized();
}

SimulatedFrame SimulateFrame(const std::vector<catalog::CatalogStar>& stars,
                             const LisCamera& camera, const Eigen::Quaterniond& cam_from_icrs,
                             const FrameNoise& noise, double epoch_jyear, std::mt19937* rng) {
  SimulatedFrame frame;
  frame.cam_from_icrs = cam_from_icrs;
  frame.focal_length_mm = camera.focal_length_mm * (1.0 + noise.focal_error_fraction);
  const double f_px = frame.focal_length_mm / (camera.pixel_pitch_um * kMmPerUm);
  const double cx = 0.5 * (camera.width_px - 1), cy = 0.5 * (camera.height_px - 1);
  const double corner_px = std::hypot(cx, cy);
  const Eigen::Matrix3d r = cam_from_icrs.toRotationMatrix();
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, noise.centroid_sigma_px);
  std::vector<double> real_fluxes;
  for (size_t i = 0; i < stars.size(); ++i) {
    if (stars[i].v_mag > noise.max_magnitude) continue;
    const Eigen::Vector3d v = r * StarUnitVectorAtEpoch(stars[i], epoch_jyear);
    if (v.z() <= 0.0) continue;
    double u = f_px * v.x() / v.z(), w = f_px * v.y() / v.z();
    const double rho = std::hypot(u, w) / corner_px;
    const double scale = 1.0 + noise.radial_distortion_px * rho * rho / corner_px;
    u *= scale;
    w *= scale;
    const double x = cx + (noise.flipped ? -u : u), y = cy + w;
    if (x < 0 || y < 0 || x > camera.width_px - 1 || y > camera.height_px - 1) continue;
    if (uniform(*rng) < noise.missing_fraction) continue;
    detect::Detection d;
    d.x_px = x + normal(*rng);
    d.y_px = y + normal(*rng);
    const double mag = stars[i].v_mag + noise.magnitude_error * (2.0 * uniform(*rng) - 1.0);
    d.flux = 1e6 * std::pow(10.0, -0.4 * mag);
    frame.detections.push_back(d);
    frame.true_catalog_index.push_back(static_cast<int>(i));
    frame.true_catalog_id.push_back(stars[i].id);
    real_fluxes.push_back(d.flux);
  }
  const int n_false = static_cast<int>(std::lround(noise.false_fraction * real_fluxes.size()));
  for (int k = 0; k < n_false; ++k) {
    detect::Detection d;
    d.x_px = uniform(*rng) * (camera.width_px - 1);
    d.y_px = uniform(*rng) * (camera.height_px - 1);
    // As bright as a random real star: hot pixels and planets compete for the pattern slots.
    d.flux = real_fluxes.empty() ? 1.0 : real_fluxes[static_cast<size_t>(uniform(*rng) * real_fluxes.size())];
    frame.detections.push_back(d);
    frame.true_catalog_index.push_back(-1);
    frame.true_catalog_id.push_back(0);
  }
  if (noise.bright_blob_frame_fraction > 0) {
    const bool blobs = uniform(*rng) < noise.bright_blob_frame_fraction;
    std::normal_distribution<double> unit(0.0, 1.0);
    double brightest = 0.0;
    for (detect::Detection& d : frame.detections) {  // star-like: the frame's stellar locus
      d.fwhm_px = 2.2 * (1.0 + 0.05 * unit(*rng));
      d.snr = 3000.0 * std::sqrt(d.flux / 1e6);
      brightest = std::max(brightest, d.flux);
    }
    for (int k = 0; blobs && k < noise.bright_blobs; ++k) {
      detect::Detection d;
      d.x_px = uniform(*rng) * (camera.width_px - 1);
      d.y_px = uniform(*rng) * (camera.height_px - 1);
      d.flux = brightest * (2.0 + 18.0 * uniform(*rng));
      d.fwhm_px = 6.0 + 14.0 * uniform(*rng);
      d.snr = 3000.0 * std::sqrt(d.flux / 1e6);
      d.flags = k % 2 ? detect::kFlagNotStar : detect::kFlagNone;
      frame.detections.push_back(d);
      frame.true_catalog_index.push_back(-1);
      frame.true_catalog_id.push_back(0);
    }
  }
  // Shuffle so that order carries no information.
  std::vector<size_t> perm(frame.detections.size());
  for (size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), *rng);
  SimulatedFrame shuffled = frame;
  for (size_t i = 0; i < perm.size(); ++i) {
    shuffled.detections[i] = frame.detections[perm[i]];
    shuffled.true_catalog_index[i] = frame.true_catalog_index[perm[i]];
    shuffled.true_catalog_id[i] = frame.true_catalog_id[perm[i]];
  }
  return shuffled;
}

LisCamera OgvtCamera() {
  LisCamera c;
  c.width_px = 5120;
  c.height_px = 3840;
  c.pixel_pitch_um = 6.4;
  c.focal_length_mm = 125.0;
  return c;
}

LisCamera SmallCamera() {
  LisCamera c;
  c.width_px = 1024;
  c.height_px = 768;
  c.pixel_pitch_um = 6.9;
  c.focal_length_mm = 35.0;
  return c;
}

double AttitudeErrorRad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

}  // namespace starcal::identify::testing
