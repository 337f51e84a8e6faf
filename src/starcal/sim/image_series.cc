#include "starcal/sim/image_series.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include <fmt/format.h>

#include "starcal/astrometry/utc_time.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/units.h"
#include "starcal/detect/detection.h"
#include "starcal/image/image_io.h"
#include "starcal/series/detections_csv.h"
#include "starcal/sim/simulator.h"

namespace starcal::sim {

namespace {

constexpr double kFwhmPerSigma = 2.3548200450309493;  // 2 sqrt(2 ln 2)

double NormalPdf(double u) { return std::exp(-0.5 * u * u) / std::sqrt(2.0 * kPi); }
double NormalCdf(double u) { return 0.5 * std::erfc(-u / std::sqrt(2.0)); }

// 1-D pixel fraction of a Gaussian (centre c, width s) in the pixel centred at i, and its
// derivatives with respect to c and s (written out here, independent of the renderer's code).
struct PixelFraction {
  double value, d_centre, d_sigma;
};
PixelFraction Fraction(int i, double c, double s) {
  const double hi = (i + 0.5 - c) / s, lo = (i - 0.5 - c) / s;
  return {NormalCdf(hi) - NormalCdf(lo), (NormalPdf(lo) - NormalPdf(hi)) / s,
          (NormalPdf(lo) * lo - NormalPdf(hi) * hi) / s};
}

bool Positive(double v) { return v > 0 && std::isfinite(v); }
bool NonNegative(double v) { return v >= 0 && std::isfinite(v); }

}  // namespace

bool ImageSeriesOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(f_number >= 0.5 && f_number <= 64)) return fail("f-number must be in [0.5, 64]");
  if (!(quantum_efficiency > 0 && quantum_efficiency <= 1)) return fail("quantum efficiency must be in (0, 1]");
  if (!(optics_transmission > 0 && optics_transmission <= 1)) return fail("optics transmission must be in (0, 1]");
  if (!Positive(zero_point_photons_per_s_cm2)) return fail("zero point must be > 0 photons/s/cm^2");
  if (!(fwhm_px >= 0.5 && fwhm_px <= 30)) return fail("PSF FWHM must be in [0.5, 30] px");
  if (!std::isfinite(sky_mag_per_arcsec2)) return fail("sky brightness must be finite");
  if (!NonNegative(dark_current_e_per_s) || !NonNegative(read_noise_e)) return fail("dark current and read noise must be >= 0");
  if (!Positive(gain_e_per_adu)) return fail("gain must be > 0 e/ADU");
  if (!(bias_adu >= 0 && bias_adu < 65535)) return fail("bias must be in [0, 65535) ADU");
  if (!Positive(full_well_e)) return fail("full well must be > 0 e");
  if (!(hot_pixel_fraction >= 0 && hot_pixel_fraction < 0.01)) return fail("hot pixel fraction must be in [0, 0.01)");
  if (!NonNegative(hot_pixel_e_per_s)) return fail("hot pixel dark current must be >= 0");
  if (!NonNegative(exact_min_snr)) return fail("exact-noise minimum SNR must be >= 0");
  if (bits != 8 && bits != 16) return fail("ADC bits must be 8 or 16");
  return true;
}

double StarSignalE(double v_mag, double focal_length_mm, double exposure_s, const ImageSeriesOptions& o) {
  const double aperture_cm = 0.1 * focal_length_mm / o.f_number;
  const double area_cm2 = 0.25 * kPi * aperture_cm * aperture_cm;
  return o.zero_point_photons_per_s_cm2 * std::pow(10.0, -0.4 * v_mag) * area_cm2 * exposure_s *
         o.optics_transmission * o.quantum_efficiency;
}

double SkySignalPerPixelE(double pixel_pitch_um, double focal_length_mm, double exposure_s,
                          const ImageSeriesOptions& o) {
  const double pixel_arcsec = pixel_pitch_um * 1e-3 / focal_length_mm * kRadToArcsec;
  // A sky of m mag/arcsec^2 over a pixel of A arcsec^2 shines like a star of m - 2.5 log10(A).
  return StarSignalE(o.sky_mag_per_arcsec2, focal_length_mm, exposure_s, o) * pixel_arcsec * pixel_arcsec;
}

image::RenderOptions FrameRenderOptions(const SimulationOptions& sim, uint64_t frame_seed) {
  const ImageSeriesOptions& o = sim.images;
  image::RenderOptions r;
  r.width_px = sim.width_px;
  r.height_px = sim.height_px;
  r.fwhm_px = o.fwhm_px;
  r.exposure_s = sim.exposure_ms * 1e-3;
  r.sky_e_per_px = SkySignalPerPixelE(sim.pixel_pitch_um, sim.focal_length_mm, r.exposure_s, o);
  r.dark_current_e_per_s = o.dark_current_e_per_s;
  r.read_noise_e = o.read_noise_e;
  r.gain_e_per_adu = o.gain_e_per_adu;
  r.bias_adu = o.bias_adu;
  r.full_well_e = o.full_well_e;
  r.hot_pixel_fraction = o.hot_pixel_fraction;
  r.hot_pixel_e_per_s = o.hot_pixel_e_per_s;
  r.hot_pixel_seed = sim.seed * 7919 + 13;  // one sensor for the whole simulation
  r.seed = frame_seed;
  r.format = o.bits == 8 ? image::PixelFormat::kUint8 : image::PixelFormat::kUint16;
  return r;
}

StarBound CentroidCrb(double x_px, double y_px, double flux_e, const image::RenderOptions& r) {
  const double s = r.fwhm_px / kFwhmPerSigma;
  const double background_e = r.sky_e_per_px + r.dark_current_e_per_s * r.exposure_s;
  const double fixed_variance = r.read_noise_e * r.read_noise_e + r.gain_e_per_adu * r.gain_e_per_adu / 12.0;
  // The detector's default window: half-size max(3, ceil(1.5 FWHM) + 1) around the peak pixel.
  const int half = std::max(3, static_cast<int>(std::ceil(1.5 * r.fwhm_px)) + 1);
  const int cx = static_cast<int>(std::lround(x_px)), cy = static_cast<int>(std::lround(y_px));
  std::vector<PixelFraction> fx, fy;
  for (int i = cx - half; i <= cx + half; ++i) fx.push_back(Fraction(i, x_px, s));
  for (int j = cy - half; j <= cy + half; ++j) fy.push_back(Fraction(j, y_px, s));
  Eigen::Matrix<double, 5, 5> fisher = Eigen::Matrix<double, 5, 5>::Zero();
  for (int j = 0; j <= 2 * half; ++j) {
    if (cy - half + j < 0 || cy - half + j >= r.height_px) continue;
    for (int i = 0; i <= 2 * half; ++i) {
      if (cx - half + i < 0 || cx - half + i >= r.width_px) continue;
      const double g = fx[i].value * fy[j].value;
      const double mean_e = background_e + flux_e * g;
      if (mean_e >= r.full_well_e) continue;
      // d(mean)/d(x, y, flux, background, sigma)
      Eigen::Matrix<double, 5, 1> d;
      d << flux_e * fx[i].d_centre * fy[j].value, flux_e * fx[i].value * fy[j].d_centre, g, 1.0,
          flux_e * (fx[i].d_sigma * fy[j].value + fx[i].value * fy[j].d_sigma);
      fisher += d * d.transpose() / (mean_e + fixed_variance);
    }
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 5, 5>> lu(fisher);
  const double inf = std::numeric_limits<double>::infinity();
  if (!lu.isInvertible()) return {inf, inf, inf};
  const Eigen::Matrix<double, 5, 5> cov = lu.inverse();
  return {std::sqrt(cov(0, 0)), std::sqrt(cov(1, 1)), std::sqrt(cov(2, 2))};
}

void WriteFrameImage(const SimulationOptions& o, const SimulatedFrame& frame, int frame_index,
                     const std::string& out_dir, series::FrameSpec* spec,
                     std::vector<series::FrameSpec>* exact_frames) {
  std::string why;
  if (!o.images.IsValid(&why)) throw OptionsError("simulate --images: " + why);
  const uint64_t frame_seed = o.seed * 1000003ull + static_cast<uint64_t>(frame_index) * 7919ull + 1;
  const image::RenderOptions render = FrameRenderOptions(o, frame_seed);
  const double exposure_s = o.exposure_ms * 1e-3;
  std::vector<image::RenderStar> stars;
  stars.reserve(frame.stars.size());
  for (const auto& s : frame.stars)
    stars.push_back({s.true_px.x(), s.true_px.y(), StarSignalE(s.v_mag, o.focal_length_mm, exposure_s, o.images)});
  image::Image img = image::RenderStarImage(stars, render);
  auto& meta = img.metadata();
  std::string start = astrometry::AddSeconds(frame.time, -0.5 * exposure_s).iso;
  if (!start.empty() && start.back() == 'Z') start.pop_back();  // FITS DATE-OBS carries no zone
  meta["DATE-OBS"] = start;
  meta["EXPTIME"] = fmt::format("{:.6f}", exposure_s);
  meta["FWHM"] = fmt::format("{:.4f}", render.fwhm_px);
  meta["SKYE"] = fmt::format("{:.4f}", render.sky_e_per_px);
  meta["BIASADU"] = fmt::format("{:.2f}", render.bias_adu);
  meta["OBJECT"] = frame.id;
  for (const auto& [name, value] : frame.temperatures_c)
    if (name.size() <= 8) meta[name] = fmt::format("{:.4f}", value);
  const std::string image_rel = "frames/" + frame.id + ".fits";
  image::WriteFits16(out_dir + "/" + image_rel, img);
  spec->image_path = (std::filesystem::absolute(out_dir) / image_rel).lexically_normal().string();
  spec->detections_path.clear();
  if (!o.images.also_detections || exact_frames == nullptr) return;
  // Exact-noise detections: the truth plus noise of each star's own bound.
  std::mt19937_64 rng(frame_seed ^ 0x9e3779b97f4a7c15ull);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<detect::Detection> detections;
  for (size_t k = 0; k < stars.size(); ++k) {
    const StarBound crb = CentroidCrb(stars[k].x_px, stars[k].y_px, stars[k].flux_e, render);
    const double gx = gauss(rng), gy = gauss(rng);  // drawn for every star: same noise whatever is kept
    if (!std::isfinite(crb.sigma_x_px) || !std::isfinite(crb.sigma_y_px)) continue;
    const double snr = stars[k].flux_e / crb.sigma_flux_e;
    if (!(snr >= o.images.exact_min_snr)) continue;
    detect::Detection d;
    d.x_px = stars[k].x_px + crb.sigma_x_px * gx;
    d.y_px = stars[k].y_px + crb.sigma_y_px * gy;
    d.flux = stars[k].flux_e / render.gain_e_per_adu;
    d.sigma_px = std::sqrt(0.5 * (crb.sigma_x_px * crb.sigma_x_px + crb.sigma_y_px * crb.sigma_y_px));
    d.fwhm_px = render.fwhm_px;
    d.snr = snr;
    detections.push_back(d);
  }
  const std::string csv_rel = "frames/" + frame.id + ".csv";
  WriteFileAtomic(out_dir + "/" + csv_rel, series::DetectionsCsvText(detections));
  series::FrameSpec exact = *spec;
  exact.image_path.clear();
  exact.detections_path = (std::filesystem::absolute(out_dir) / csv_rel).lexically_normal().string();
  exact_frames->push_back(exact);
}

void WriteExactDetectionsManifest(const series::Manifest& manifest,
                                  const std::vector<series::FrameSpec>& exact_frames,
                                  const std::string& out_dir) {
  series::Manifest exact = manifest;
  exact.frames = exact_frames;
  const std::string abs_out = std::filesystem::absolute(out_dir).lexically_normal().string();
  WriteFileAtomic(out_dir + "/manifest_detections.json", series::ManifestToJson(exact, abs_out).dump(2) + "\n");
}

}  // namespace starcal::sim
