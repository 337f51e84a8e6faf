// Writes the seed corpora of the fuzz targets whose inputs starcal itself writes (committed in
// fuzz/corpus/<target>/; rerun after a format change): map's calibration + CSV inputs, truth.json,
// the design grid, the pattern-database and catalogue cache files, the resume cache, the files
// of a run folder `report` reads, export's frames.csv and temperature block, each through the
// library's own writers (camera::ToJson, CsvWriter, PatternDatabase::Save, EncodeCatalogCache,
// pipeline::FrameReportToJson, calibrate::CalibrationJson / FramesCsv / WriteStarsCsv,
// pipeline::AccuracyJson, analysis::TemperatureModelJson) on small made-up cameras and skies.
// Usage: fuzz_make_library_seeds <corpus folder>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_cameras.h"
#include "fuzz_support.h"
#include "report_run_folder.h"
#include "starcal/analysis/colour_model.h"
#include "starcal/analysis/distortion_maps.h"
#include "starcal/analysis/temperature.h"
#include "starcal/calibration/calibration.h"
#include "starcal/camera/camera_json.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/catalog/catalog_cache.h"
#include "starcal/core/csv.h"
#include "starcal/core/file_checksum.h"
#include "starcal/identify/pattern_database.h"
#include "starcal/pipeline/resume.h"

namespace {

using namespace starcal;
using nlohmann::json;
std::string root;

void Put(const std::string& target, const std::string& name, const std::string& bytes) {
  std::filesystem::create_directories(root + "/" + target);
  std::ofstream(root + "/" + target + "/" + name, std::ios::binary) << bytes;
}

// fuzz_design_grid's camera.
camera::CameraModel PolynomialCamera() { return fuzz::PolynomialCamera(); }

// A polynomial fit of `coefficients` about x_reference (covariance: 1e-6 of each squared).
analysis::PolynomialFit Fit(double x_reference, const std::vector<double>& coefficients) {
  analysis::PolynomialFit f;
  f.ok = true;
  f.x_reference = x_reference;
  f.coefficients = Eigen::Map<const Eigen::VectorXd>(coefficients.data(), coefficients.size());
  f.covariance = (1e-6 * f.coefficients.array().square() + 1e-12).matrix().asDiagonal();
  f.points = 12;
  return f;
}

// calibration.json of the camera with every optional block map applies, the temperature and
// colour blocks written by the analysis' writers: uncertainty, a temperature law of sensor T4
// valid over [10, 30] C, a colour term of class M, a pixel-phase block.
json FullCalibration(const camera::CameraModel& cam) {
  json j = camera::ToJson(cam);
  j["uncertainty"] = {{"principal_point_x_px", 0.25}, {"principal_point_y_px", 0.3}, {"focal_length_um", 0.8}};
  analysis::TemperatureModel law;
  law.sensor = "T4";
  law.reference_c = 20.0;
  law.min_c = 10.0;
  law.max_c = 30.0;
  law.focal_mm = Fit(20.0, {25.001, 1.2e-3, 2e-6});
  law.u0_mm = Fit(20.0, {0.011, -1e-5});
  law.v0_mm = Fit(20.0, {-0.021});
  j["temperature_model"] = analysis::TemperatureModelJson(law);
  analysis::ColourModel colour;
  colour.in_model = true;
  colour.degree = 1;
  colour.radius_mm = cam.sensor.NormalisationRadiusMm();
  colour.test.ok = colour.test.significant = true;
  colour.test.classes = 2;
  colour.test.p_value = 1e-6;
  analysis::ClassCorrection m;
  m.spectral_class = 'M';
  m.stars = 40;
  m.du_um = Eigen::Vector3d(0.12, -0.03, 0.05);
  m.dv_um = Eigen::Vector3d(-0.07, 0.02, 0.04);
  m.covariance_um2 = 1e-4 * Eigen::Matrix3d::Identity();
  colour.classes.push_back(m);
  j["colour_model"] = analysis::ColourModelJson(colour);
  j["pixel_phase"] = {{"x_sin_px", {0.02, -0.004}}, {"y_sin_px", {0.015}}};
  return j;
}

void MapSeeds() {
  const camera::CameraModel cam = PolynomialCamera();
  const json full = FullCalibration(cam);
  const Calibration calibration = Calibration::FromJson(full, "seed.json");
  CsvWriter pixels({"x_px", "y_px"});
  CsvWriter directions({"X", "Y", "Z"});
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(319.5, 239.5), Eigen::Vector2d(639, 479),
                                  Eigen::Vector2d(-20, 500)}) {
    pixels.Add(p.x()).Add(p.y()).EndRow();
    const Eigen::Vector3d d = calibration.DirectionFromPixel(p);
    directions.Add(d.x()).Add(d.y()).Add(d.z()).EndRow();
  }
  const std::string plain = camera::ToJson(cam).dump();
  Put("fuzz_map", "pixels.txt", "pixels\n" + plain + "\n--\n" + pixels.text());
  Put("fuzz_map", "directions.txt", "directions\n" + plain + "\n--\n" + directions.text());
  Put("fuzz_map", "full_pixels.txt", "pixels t=25 class=M phase\n" + full.dump() + "\n--\n" + pixels.text());
  Put("fuzz_map", "full_directions_clamped.txt", "directions t=5 phase\n" + full.dump() + "\n--\n" + directions.text());
  const camera::CameraModel brown =
      camera::CameraModel::BrownConrady({1024, 768, 6.9}, 35.0, {0.02, -0.01}, {-1.1e-3, 2e-4, 0.0, 1.5e-5, -1e-5});
  Put("fuzz_map", "brown_pixels.txt", "pixels\n" + camera::ToJson(brown).dump() + "\n--\n" + pixels.text());
}

void TruthSeed() {
  json frames = json::array();
  for (int k = 0; k < 2; ++k) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3 * k, Eigen::Vector3d(0.2, 0.5, 1.0).normalized()));
    frames.push_back({{"id", "f00" + std::to_string(k)},
                      {"series", "s01"},
                      {"time_utc", "2016-07-02T21:00:00.000Z"},
                      {"cam_from_icrs", {q.w(), q.x(), q.y(), q.z()}},
                      {"focal_length_mm", 25.0 + 1e-3 * k},
                      {"temperatures_c", {{"T4", 20.0 + k}}}});
  }
  json truth;
  truth["camera"] = camera::ToJson(PolynomialCamera());
  truth["temperature_reference_c"] = 20.0;
  truth["focal_slope_um_per_c"] = 1.2;
  truth["focal_sensor"] = "T4";
  truth["frames"] = frames;
  Put("fuzz_truth", "truth.json", truth.dump(1) + "\n");
}

void DesignGridSeed() {
  const camera::CameraModel cam = PolynomialCamera();
  CsvWriter w({"x_px", "y_px", "dx_um", "dy_um"});
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d px(i * 639.0 / 3, j * 479.0 / 3);
      const Eigen::Vector2d d = analysis::DistortionUm(cam, px) + Eigen::Vector2d(0.05 * i, -0.03 * j);
      w.Add(px.x()).Add(px.y()).Add(d.x()).Add(d.y()).EndRow();
    }
  Put("fuzz_design_grid", "design.csv", w.text());
}

// A made-up sky: `n` stars spiralling over a cap of ~12 deg around (RA, Dec) = (1, 0.3) rad.
std::vector<catalog::CatalogStar> SmallSky(int n) {
  std::vector<catalog::CatalogStar> stars(n);
  for (int k = 0; k < n; ++k) {
    catalog::CatalogStar& s = stars[k];
    s.id = 1000 + k;
    s.ra_rad = 1.0 + 0.1 * std::sqrt(k + 1.0) * std::cos(2.4 * k);
    s.dec_rad = 0.3 + 0.1 * std::sqrt(k + 1.0) * std::sin(2.4 * k) / 3;
    s.pm_ra_cosdec_mas_yr = 5.0 * k;
    s.pm_dec_mas_yr = -3.0 * k;
    s.v_mag = 2.0f + 0.2f * k;
    s.b_v = 0.6f;
    s.has_b_v = true;
    s.spectral_class = "BAFGKM"[k % 6];
  }
  return stars;
}

void PatternDatabaseSeed() {
  identify::PatternDatabaseOptions o;
  o.pattern_fov_deg = 12.0;
  o.pattern_stars_per_field = 5;
  o.lattice_spacing_fraction = 0.5;
  const identify::PatternDatabase db = identify::BuildPatternDatabase(SmallSky(10), o);
  const std::string path = root + "/fuzz_pattern_database/small.lisdb";
  std::filesystem::create_directories(root + "/fuzz_pattern_database");
  db.Save(path);
}

void CatalogCacheSeed() {
  catalog::CatalogSummary summary;
  summary.format = "hip2";
  summary.source = "/data/hip2.dat";
  summary.files = {{"/data/hip2.dat", "xxh3_64:0011223344556677"}};
  summary.identity = "fnv1a64:8899aabbccddeeff";
  summary.max_magnitude = 6.5;
  summary.records_read = 4;
  summary.kept = 3;  // DecodeCatalogCache checks it against the stars
  summary.skipped_fainter = 1;
  summary.notes = {"made-up stars"};
  Put("fuzz_catalog_cache", "three.cache", catalog::EncodeCatalogCache(fuzz::kCatalogCacheKey, SmallSky(3), summary));
}

void ResumeCacheSeeds() {
  calibrate::FrameReport r;
  r.frame_id = "f001";
  r.series = "s01";
  r.time_utc = "2016-07-02T21:00:00.000Z";
  r.exposure_ms = 1000;
  r.temperatures_c = {{"T4", 20.5}};
  r.stars_detected = 2;
  r.identification_rms_um = 0.4;
  r.false_match_probability = 1e-12;
  r.identified_by = "lost_in_space";
  r.identification_ms = 12.5;
  r.identification.ok = true;
  r.identification.cam_from_icrs = Eigen::Quaterniond(0.9, 0.1, -0.2, 0.3).normalized();
  r.identification.focal_length_mm = 25.01;
  r.identification.residual_rms_px = 0.08;
  r.identification.stars_detected = 2;
  for (const catalog::CatalogStar& s : SmallSky(2)) {
    identify::StarObservation o;
    o.detection_index = static_cast<int>(r.identification.stars.size());
    o.measured_px = {10.5 + 100 * o.detection_index, 20.25};
    o.sigma_px = 0.05;
    o.flux = 1500;
    o.catalog_index = o.detection_index;
    o.catalog_id = s.id;
    o.direction_icrs = catalog::UnitVectorIcrs(s);
    o.v_mag = s.v_mag;
    o.b_v = s.b_v;
    o.spectral_class = s.spectral_class;
    o.predicted_px = o.measured_px + Eigen::Vector2d(0.01, -0.02);
    r.identification.stars.push_back(o);
  }
  const std::string checksum = BytesChecksum(fuzz::kResumeFrameInput);
  const auto file = [&](const std::vector<calibrate::FrameReport>& reports) {
    json list = json::array();
    for (const auto& report : reports)
      list.push_back({{"input_checksum", checksum}, {"report", pipeline::FrameReportToJson(report)}});
    return json{{"key", fuzz::kResumeKey}, {"frames", list}}.dump() + "\n";
  };
  Put("fuzz_resume_cache", "identified.json", file({r}));
  calibrate::FrameReport failed = r;
  failed.frame_id = "f002";
  failed.status = calibrate::FrameStatus::kRejected;
  failed.reason = "minority parity";
  failed.parity = Parity::kFlipped;
  failed.identification.stars.clear();
  failed.identification_rms_um = NAN;
  Put("fuzz_resume_cache", "batch.json", file({failed, r}));
}

// fuzz_report: one seed per file of the run folder ("<name>\n<content>", fuzz_report.cc).
void ReportSeeds() {
  for (const auto& [name, text] : fuzz::ReportRunFolder()) {
    std::string seed = name;
    for (char& c : seed)
      if (c == '/' || c == '.') c = '_';
    Put("fuzz_report", seed + ".txt", name + "\n" + text);
  }
}

// fuzz_export_frames: "<--frame-id>\n<frames.csv>" (fuzz_export_frames.cc), the run folder's
// three-frame frames.csv with a frame chosen, and its one-frame form with none.
void ExportFramesSeeds() {
  std::string frames;
  for (const auto& [name, text] : fuzz::ReportRunFolder())
    if (name == "frames.csv") frames = text;
  Put("fuzz_export_frames", "three_frames.txt", "f001\n" + frames);
  const size_t second_row = frames.find('\n', frames.find('\n') + 1);
  Put("fuzz_export_frames", "one_frame.txt", "\n" + frames.substr(0, second_row + 1));
}

// fuzz_temperature_table: calibration.json with a polynomial temperature law (sensor T4, valid
// over [10, 30] C), with the type "none" block CalibrationJson writes, and with no block.
void TemperatureTableSeeds() {
  const camera::CameraModel cam = PolynomialCamera();
  Put("fuzz_temperature_table", "polynomial_law.json", FullCalibration(cam).dump(1) + "\n");
  Put("fuzz_temperature_table", "none_block.json", fuzz::ReportRunFolder().front().second);
  Put("fuzz_temperature_table", "no_block.json", camera::ToJson(cam).dump() + "\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <corpus folder>\n", argv[0]);
    return 2;
  }
  root = argv[1];
  MapSeeds();
  TruthSeed();
  DesignGridSeed();
  PatternDatabaseSeed();
  CatalogCacheSeed();
  ResumeCacheSeeds();
  ReportSeeds();
  ExportFramesSeeds();
  TemperatureTableSeeds();
  return 0;
}
