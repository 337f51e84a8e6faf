// starcal simulate: a synthetic calibration series from the real sky.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "commands.h"
#include "common.h"
#include "step_progress.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/csv.h"
#include "starcal/core/error.h"
#include "starcal/sim/simulator.h"

namespace starcal::cli {

namespace {

// The simulated lens's true distortion D (SPEC sign: corrected = measured + D) on a 17 x 13
// pixel grid corner to corner, in the design-grid format `starcal analyse --design-grid` reads
// (x_px,y_px,dx_um,dy_um): what an optical design program would export for this lens.
std::string DesignGridCsv(const camera::CameraModel& lens) {
  CsvWriter csv({"x_px", "y_px", "dx_um", "dy_um"});
  const int cols = 17, rows = 13;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector2d px((lens.sensor.width_px - 1.0) * c / (cols - 1), (lens.sensor.height_px - 1.0) * r / (rows - 1));
      const Eigen::Vector2d d_um = lens.DistortionMm(lens.sensor.SensorMmFromPixel(px)) * 1e3;
      csv.Add(px.x()).Add(px.y()).Add(d_um.x()).Add(d_um.y()).EndRow();
    }
  return csv.text();
}

}  // namespace

Command AddSimulate(CLI::App& app) {
  auto* sub = app.add_subcommand("simulate", "Simulate a calibration series: manifest, detections CSVs, truth.json, design_distortion.csv");
  struct Args {
    std::string preset = "ogvt", mode = "rotation", out, catalog, catalog_format = "auto", parity = "normal";
    std::string distortion = "brown_conrady", start = "2016-07-02T21:00:00.000Z";
    int frames = 72, series = 1, stars = 300;
    double sigma_um = 0.3, missed = 0, false_fraction = 0, interval_s = -1, step_deg = 10;
    double ra = 280, dec = 40, roll = 0, az = 180, el = 45, lat = 55.7, lon = 37.6, height = 200;
    double pressure = 990, air_temp = 20, humidity = 0.5, wavelength = 0.65;
    double temp_start = 20, temp_end = 20, slope = 1.2, hint_error = 1.0, f_error = 0, max_mag = 9.0;
    double exposure = 1000;
    bool ground = false, sigma_by_mag = false;
    uint64_t seed = 1;
    std::string lateral_colour;  // "M=0.2,B=0"
    double width = 0, height_px = 0, pitch = 0, focal = 0;
    bool images = false, also_detections = false, quiet = false;
    double f_number = 0;  // 0 = the preset's (OG-VT f/4, tetra3 f/1.9)
    sim::ImageSeriesOptions image;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("--preset", a->preset, "Camera preset: ogvt (5120x3840, 6.4 um, f=125 mm) or tetra3 (1024x768, 6.9 um, f=35 mm)")
      ->check(CLI::IsMember({"ogvt", "tetra3"}))->capture_default_str();
  sub->add_option("--mode", a->mode, "rotation (platform turns about the boresight) or static (the sky drifts)")
      ->check(CLI::IsMember({"rotation", "static"}))->capture_default_str();
  sub->add_option("--frames", a->frames, "Frames per series")->check(CLI::Range(1, 100000))->capture_default_str();
  sub->add_option("--series", a->series, "Number of series")->check(CLI::Range(1, 1000))->capture_default_str();
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_option("--stars", a->stars, "Brightest stars per frame")->check(CLI::Range(3, 100000))->capture_default_str();
  sub->add_option("--sigma-um", a->sigma_um, "Centroid noise, 1-sigma per axis (um)")->check(CLI::Range(0.0, 100.0))->capture_default_str();
  sub->add_flag("--sigma-by-magnitude", a->sigma_by_mag, "Scale the noise with magnitude (photon noise)");
  sub->add_option("--missed", a->missed, "Fraction of stars not detected")->check(CLI::Range(0.0, 0.99))->capture_default_str();
  sub->add_option("--false", a->false_fraction, "False detections as a fraction of the stars")->check(CLI::Range(0.0, 10.0))->capture_default_str();
  sub->add_option("--distortion", a->distortion, "True distortion: brown_conrady, polynomial or none")
      ->check(CLI::IsMember({"brown_conrady", "polynomial", "none"}))->capture_default_str();
  sub->add_option("--start", a->start, "Start time, UTC ISO 8601")->capture_default_str();
  sub->add_option("--interval-s", a->interval_s, "Seconds between frames (default 8 rotation, 4 static)");
  sub->add_option("--step-deg", a->step_deg, "Platform step about the boresight (rotation mode, deg)")->capture_default_str();
  sub->add_option("--exposure-ms", a->exposure, "Exposure written to the manifest (ms)")->capture_default_str();
  sub->add_option("--ra", a->ra, "Boresight RA in space (deg)")->capture_default_str();
  sub->add_option("--dec", a->dec, "Boresight Dec in space (deg)")->check(CLI::Range(-90.0, 90.0))->capture_default_str();
  sub->add_option("--roll", a->roll, "Roll at platform angle 0 (deg)")->capture_default_str();
  sub->add_flag("--ground", a->ground, "Camera on the ground (site below): refraction and diurnal aberration");
  sub->add_option("--azimuth", a->az, "Ground: azimuth of the boresight (deg from north through east)")->capture_default_str();
  sub->add_option("--elevation", a->el, "Ground: elevation of the boresight (deg)")->check(CLI::Range(5.0, 90.0))->capture_default_str();
  sub->add_option("--latitude", a->lat, "Ground: site latitude (deg)")->check(CLI::Range(-90.0, 90.0))->capture_default_str();
  sub->add_option("--longitude", a->lon, "Ground: site longitude (deg, east positive)")->capture_default_str();
  sub->add_option("--height-m", a->height, "Ground: site height (m)")->capture_default_str();
  sub->add_option("--pressure-hpa", a->pressure, "Ground: air pressure (hPa)")->check(CLI::Range(0.0, 1200.0))->capture_default_str();
  sub->add_option("--air-temperature-c", a->air_temp, "Ground: air temperature (C)")->capture_default_str();
  sub->add_option("--humidity", a->humidity, "Ground: relative humidity (0..1)")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  sub->add_option("--wavelength-um", a->wavelength, "Ground: effective wavelength (um)")->capture_default_str();
  sub->add_option("--temperature-start-c", a->temp_start, "Lens temperature T4 at the first frame (C)")->capture_default_str();
  sub->add_option("--temperature-end-c", a->temp_end, "Lens temperature T4 at the last frame of a series (C)")->capture_default_str();
  sub->add_option("--focal-slope-um-per-c", a->slope, "df/dT4 (um/C)")->capture_default_str();
  sub->add_option("--hint-error-deg", a->hint_error, "Error of the pointing hints (deg)")->check(CLI::Range(0.0, 10.0))->capture_default_str();
  sub->add_option("--nominal-focal-error", a->f_error, "Relative error of the manifest focal length")->check(CLI::Range(-0.3, 0.3))->capture_default_str();
  sub->add_option("--catalog", a->catalog, "Catalogue path (default: Stellarium star files)");
  sub->add_option("--catalog-format", a->catalog_format, "auto, stellarium, hip_main, hip2")->capture_default_str();
  sub->add_option("--max-magnitude", a->max_mag, "Faintest V")->capture_default_str();
  sub->add_option("--width-px", a->width, "Custom sensor width (px)");
  sub->add_option("--height-px", a->height_px, "Custom sensor height (px)");
  sub->add_option("--pitch-um", a->pitch, "Custom pixel pitch (um)");
  sub->add_option("--focal-mm", a->focal, "Custom true focal length (mm)");
  sub->add_option("--seed", a->seed, "Random seed")->capture_default_str();
  sub->add_option("--parity", a->parity, "Readout parity of the camera: normal, or flipped (a mirrored sensor x axis)")
      ->check(CLI::IsMember({"normal", "flipped"}))->capture_default_str();
  sub->add_option("--lateral-colour", a->lateral_colour,
                  "Lateral colour: CLASS=UM,... radial shift (um) at the half diagonal per spectral class, e.g. M=0.2");
  // Hostile skies (sim/hostile_sky.h): any of these turns them on.
  auto hostile = std::make_shared<sim::HostileSkyOptions>();
  sub->add_option("--hot-pixels", hostile->hot_pixels, "Hostile sky: hot pixels (same place every frame)");
  sub->add_option("--trails", hostile->trails_per_frame, "Hostile sky: satellite/aircraft trails per frame");
  sub->add_option("--planets", hostile->planets_per_frame, "Hostile sky: bright non-catalogue points per frame");
  sub->add_flag("--moon", hostile->moon, "Hostile sky: the Moon in every frame");
  sub->add_option("--clouds", hostile->cloud_frame_fraction, "Hostile sky: fraction of frames clouded over half the frame");
  sub->add_option("--defocus", hostile->defocus_factor, "Hostile sky: sigma and FWHM scale (>= 1)");
  sub->add_option("--false-stars", hostile->false_star_fraction, "Hostile sky: star-like false detections (fraction)");
  sub->add_option("--hostile-seed", hostile->seed, "Hostile sky: random seed")->capture_default_str();
  // Rendered images (simulate --images); defaults describe the OG-VT (CMV20000, f/4).
  sub->add_flag("--quiet", a->quiet, "No progress output");
  sub->add_flag("--images", a->images, "Render 16-bit FITS frames (frames reference 'image') instead of detections CSVs");
  sub->add_flag("--also-detections", a->also_detections,
                "With --images: also write exact-noise detections (truth + Cramer-Rao noise) as frames/<id>.csv "
                "and manifest_detections.json");
  auto& im = a->image;
  sub->add_option("--f-number", a->f_number, "Focal ratio (aperture = f / N; default 4 for ogvt, 1.9 for tetra3)")
      ->check(CLI::Range(0.5, 64.0));
  sub->add_option("--qe", im.quantum_efficiency, "Mean quantum efficiency")->check(CLI::Range(0.01, 1.0))->capture_default_str();
  sub->add_option("--transmission", im.optics_transmission, "Optics throughput")->check(CLI::Range(0.01, 1.0))->capture_default_str();
  sub->add_option("--zero-point", im.zero_point_photons_per_s_cm2, "Photons/s/cm^2 from a V=0 star in the band")
      ->check(CLI::Range(1.0, 1e9))->capture_default_str();
  sub->add_option("--fwhm-px", im.fwhm_px, "PSF FWHM (px)")->check(CLI::Range(0.5, 30.0))->capture_default_str();
  sub->add_option("--sky-mag-arcsec2", im.sky_mag_per_arcsec2, "Sky brightness (V mag/arcsec^2)")->capture_default_str();
  sub->add_option("--dark-e-per-s", im.dark_current_e_per_s, "Dark current (e/s/px)")->check(CLI::Range(0.0, 1e6))->capture_default_str();
  sub->add_option("--read-noise-e", im.read_noise_e, "Read noise (e)")->check(CLI::Range(0.0, 1e4))->capture_default_str();
  sub->add_option("--gain", im.gain_e_per_adu, "Gain (e/ADU)")->check(CLI::Range(0.01, 1e4))->capture_default_str();
  sub->add_option("--bias-adu", im.bias_adu, "Bias (ADU)")->check(CLI::Range(0.0, 60000.0))->capture_default_str();
  sub->add_option("--bits", im.bits, "ADC depth: 16, or 8 (codes 0..255)")->check(CLI::IsMember({8, 16}))->capture_default_str();
  sub->add_option("--full-well-e", im.full_well_e, "Full well (e)")->check(CLI::Range(1.0, 1e8))->capture_default_str();
  sub->add_option("--hot-pixel-fraction", im.hot_pixel_fraction, "Fraction of hot pixels")->check(CLI::Range(0.0, 0.0099))->capture_default_str();
  sub->add_option("--hot-pixel-e-per-s", im.hot_pixel_e_per_s, "Extra dark current of hot pixels (e/s)")->capture_default_str();
  Runner run = [a, hostile]() {
    sim::SimulationOptions o = a->preset == "tetra3" ? sim::SimulationOptions::Tetra3() : sim::SimulationOptions();
    o.parity = a->parity == "flipped" ? Parity::kFlipped : Parity::kNormal;
    if (a->width > 0) o.width_px = static_cast<int>(a->width);
    if (a->height_px > 0) o.height_px = static_cast<int>(a->height_px);
    if (a->pitch > 0) o.pixel_pitch_um = a->pitch;
    if (a->focal > 0) o.focal_length_mm = a->focal;
    o.mode = a->mode == "static" ? sim::ShootingMode::kStatic : sim::ShootingMode::kRotation;
    o.frames = a->frames;
    o.series = a->series;
    o.frame_interval_s = a->interval_s >= 0 ? a->interval_s : (a->mode == "static" ? 4.0 : 8.0);
    o.rotation_step_deg = a->step_deg;
    o.start_utc = a->start;
    o.exposure_ms = a->exposure;
    o.distortion = a->distortion;
    o.stars_per_frame = a->stars;
    o.centroid_sigma_um = a->sigma_um;
    o.sigma_by_magnitude = a->sigma_by_mag;
    o.missed_fraction = a->missed;
    o.false_fraction = a->false_fraction;
    o.ra_deg = a->ra;
    o.dec_deg = a->dec;
    o.roll_deg = a->roll;
    o.azimuth_deg = a->az;
    o.elevation_deg = a->el;
    if (a->ground) {
      astrometry::Site s;
      s.latitude_deg = a->lat;
      s.longitude_deg = a->lon;
      s.height_m = a->height;
      s.pressure_hpa = a->pressure;
      s.temperature_c = a->air_temp;
      s.relative_humidity = a->humidity;
      s.wavelength_um = a->wavelength;
      o.site = s;
    }
    o.temperature_start_c = a->temp_start;
    o.temperature_end_c = a->temp_end;
    o.focal_slope_um_per_c = a->slope;
    o.pointing_hint_error_deg = a->hint_error;
    o.nominal_focal_error = a->f_error;
    o.seed = a->seed;
    for (size_t p = 0; p < a->lateral_colour.size();) {  // "M=0.2,B=-0.1"
      const size_t e = std::min(a->lateral_colour.find(',', p), a->lateral_colour.size());
      const std::string item = a->lateral_colour.substr(p, e - p);
      char* end = nullptr;
      const double um = item.size() > 2 ? std::strtod(item.c_str() + 2, &end) : 0.0;
      if (item.size() < 3 || item[1] != '=' || !end || *end) throw OptionsError("simulate: bad --lateral-colour item '" + item + "'");
      o.lateral_colour_um[item[0]] = um;
      p = e + 1;
    }
    o.hostile = *hostile;
    o.hostile.enabled = hostile->hot_pixels > 0 || hostile->trails_per_frame > 0 || hostile->planets_per_frame > 0 ||
                        hostile->moon || hostile->cloud_frame_fraction > 0 || hostile->defocus_factor != 1.0 ||
                        hostile->false_star_fraction > 0;
    o.images = a->image;
    o.images.enabled = a->images;
    o.images.also_detections = a->also_detections;
    o.images.f_number = a->f_number > 0 ? a->f_number : (a->preset == "tetra3" ? 1.9 : 4.0);
    if (a->also_detections && !a->images) throw OptionsError("simulate: --also-detections needs --images");
    catalog::CatalogOptions co;
    co.path = a->catalog.empty() ? "" : std::filesystem::absolute(a->catalog).string();
    co.format = a->catalog_format;
    co.max_magnitude = a->max_mag;
    std::string why;
    if (!o.IsValid(&why)) throw OptionsError("simulate: " + why);
    const catalog::Catalog cat = catalog::Catalog::Load(co);
    std::printf("catalogue: %s\n", cat.description().c_str());
    const auto frames = [&] {
      StepProgress step("simulate", a->quiet);
      return sim::SimulateSeries(o, cat, co, a->out);
    }();
    WriteFileAtomic(a->out + "/design_distortion.csv", DesignGridCsv(sim::TrueCamera(o)));  // the lens at the reference temperature
    size_t stars = 0;
    for (const auto& f : frames) stars += f.stars.size();
    std::printf("simulated %zu frames, %.1f stars per frame -> %s/manifest.json, truth.json, design_distortion.csv\n",
                frames.size(), double(stars) / frames.size(), a->out.c_str());
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
