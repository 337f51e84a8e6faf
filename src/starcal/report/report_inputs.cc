#include "starcal/report/report_inputs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <unordered_map>

#include <fmt/format.h>

#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"

namespace starcal::report {

namespace {

namespace fs = std::filesystem;

// A number field, NaN when empty; throws InputError naming file and line when not a number.
double OptionalNumber(const CsvTable& t, size_t row, size_t col) {
  if (t.Field(row, col).empty() || t.Field(row, col) == "nan") return NAN;
  return t.Number(row, col);
}

// An integer field in [0, max] (empty: 0 when `empty_is_zero`); InputError "<file>:<line>: ..."
// otherwise (a cast of 1e300 to int would be undefined behaviour).
long long CountField(const CsvTable& t, size_t row, size_t col, double max, bool empty_is_zero) {
  if (empty_is_zero && (t.Field(row, col).empty() || t.Field(row, col) == "nan")) return 0;
  const double v = t.Number(row, col);
  if (!(v >= 0.0 && v <= max && std::floor(v) == v))
    throw InputError(t.source() + ":" + std::to_string(t.LineOf(row)),
                     "'" + t.header()[col] + "' is not an integer from 0 to " + fmt::format("{:.0f}", max));
  return static_cast<long long>(v);
}

std::vector<FrameRow> ReadFrames(const std::string& path) {
  const CsvTable t = CsvTable::Read(path);
  const size_t c_id = t.Column("frame_id"), c_series = t.Column("series"),
               c_time = t.Column("time_utc"), c_exp = t.Column("exposure_ms"),
               c_ident = t.Column("stars_identified"), c_used = t.Column("stars_used"),
               c_rms = t.Column("residual_rms_um"), c_sx = t.Column("sigma_x_arcsec"),
               c_sy = t.Column("sigma_y_arcsec"), c_sz = t.Column("sigma_z_arcsec"),
               c_status = t.Column("status");
  const size_t c_reason = t.HasColumn("reason") ? t.Column("reason") : c_status;
  std::vector<std::pair<std::string, size_t>> temperature_columns;
  for (size_t c = 0; c < t.header().size(); ++c) {
    const std::string& h = t.header()[c];
    const std::string prefix = "temperature_", suffix = "_c";
    if (h.size() > prefix.size() + suffix.size() && h.compare(0, prefix.size(), prefix) == 0 &&
        h.compare(h.size() - suffix.size(), suffix.size(), suffix) == 0)
      temperature_columns.emplace_back(
          h.substr(prefix.size(), h.size() - prefix.size() - suffix.size()), c);
  }
  std::vector<FrameRow> frames;
  for (size_t r = 0; r < t.num_rows(); ++r) {
    FrameRow f;
    f.frame_id = t.Field(r, c_id);
    f.series = t.Field(r, c_series);
    f.time_utc = t.Field(r, c_time);
    f.status = t.Field(r, c_status);
    f.reason = c_reason != c_status ? t.Field(r, c_reason) : "";
    f.exposure_ms = OptionalNumber(t, r, c_exp);
    const double max_count = std::numeric_limits<int>::max();
    f.stars_identified = static_cast<int>(CountField(t, r, c_ident, max_count, true));
    f.stars_used = static_cast<int>(CountField(t, r, c_used, max_count, true));
    f.residual_rms_um = OptionalNumber(t, r, c_rms);
    f.attitude_sigma_arcsec = {OptionalNumber(t, r, c_sx), OptionalNumber(t, r, c_sy),
                               OptionalNumber(t, r, c_sz)};
    for (const auto& [name, c] : temperature_columns) {
      const double v = OptionalNumber(t, r, c);
      if (std::isfinite(v)) f.temperatures_c[name] = v;
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

constexpr size_t kStarRowsPerPiece = 1 << 14;

// Lines of a file (an upper bound of its rows), counted in 1 MB blocks.
size_t CountLines(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> block(1 << 20);
  size_t lines = 0;
  while (in.read(block.data(), static_cast<std::streamsize>(block.size())) || in.gcount() > 0)
    lines += static_cast<size_t>(std::count(block.data(), block.data() + in.gcount(), '\n'));
  return lines;
}

// stars.csv read in pieces (a long series' file is gigabytes): only the rows are kept, in a
// vector reserved for the file's lines (no doubling on the way).
std::vector<StarRow> ReadStars(const std::string& path, const std::vector<FrameRow>& frames) {
  std::unordered_map<std::string, int> frame_index;
  for (size_t i = 0; i < frames.size(); ++i) frame_index[frames[i].frame_id] = static_cast<int>(i);
  std::vector<StarRow> stars;
  stars.reserve(CountLines(path));
  CsvTable::ReadInPieces(path, kStarRowsPerPiece, [&](const CsvTable& t) {
    const size_t c_id = t.Column("frame_id"), c_cat = t.Column("catalog_id"), c_x = t.Column("x_px"),
                 c_y = t.Column("y_px"), c_rx = t.Column("residual_x_um"),
                 c_ry = t.Column("residual_y_um"), c_ux = t.Column("residual_uncorrected_x_um"),
                 c_uy = t.Column("residual_uncorrected_y_um"), c_mag = t.Column("mag"),
                 c_bv = t.Column("bv"), c_class = t.Column("spectral_class"),
                 c_used = t.Column("used");
    for (size_t r = 0; r < t.num_rows(); ++r) {
      StarRow s;
      s.frame_id = t.Field(r, c_id);
      s.catalog_id = CountField(t, r, c_cat, 9007199254740992.0, false);  // ids up to 2^53, exact in a double
      s.measured_px = {t.Number(r, c_x), t.Number(r, c_y)};
      s.residual_um = {OptionalNumber(t, r, c_rx), OptionalNumber(t, r, c_ry)};
      s.residual_uncorrected_um = {OptionalNumber(t, r, c_ux), OptionalNumber(t, r, c_uy)};
      s.mag = OptionalNumber(t, r, c_mag);
      s.bv = OptionalNumber(t, r, c_bv);
      const std::string& cls = t.Field(r, c_class);
      s.spectral_class = cls.empty() ? '?' : cls[0];
      s.used = t.Field(r, c_used) == "1";
      const auto it = frame_index.find(s.frame_id);
      s.frame_index = it == frame_index.end() ? -1 : it->second;
      stars.push_back(std::move(s));
    }
  });
  stars.shrink_to_fit();
  return stars;
}

}  // namespace

ReportInputs ReadReportInputs(const std::string& dir) {
  ReportInputs in;
  in.dir = dir;
  if (!fs::is_directory(dir)) throw InputError(dir, "not a folder (expected an output folder of starcal calibrate/run)");
  const std::string calibration_path = dir + "/calibration.json";
  if (!fs::exists(calibration_path))
    throw InputError(calibration_path, "missing (run starcal calibrate or starcal run first)");
  in.calibration = ReadJsonFile(calibration_path);
  in.camera = camera::CameraModelFromJson(in.calibration, calibration_path);
  in.frames = ReadFrames(dir + "/frames.csv");
  in.stars = ReadStars(dir + "/stars.csv", in.frames);
  const std::string accuracy_path = dir + "/accuracy.json";
  if (fs::exists(accuracy_path)) {
    try {
      in.accuracy = ReadJsonFile(accuracy_path);
    } catch (const Error& e) {
      in.notes.push_back(e.what());
    }
  }
  const fs::path analysis_dir = fs::path(dir) / "analysis";
  std::error_code ec;
  if (fs::is_directory(analysis_dir, ec)) {
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(analysis_dir, ec))
      if (entry.is_regular_file()) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const auto& p : files) {
      const std::string ext = p.extension().string();
      if (ext != ".csv" && ext != ".json") continue;
      AnalysisFile a;
      a.name = p.filename().string();
      a.path = p.string();
      try {
        if (ext == ".csv") a.table = CsvTable::Read(a.path);
        else a.json = ReadJsonFile(a.path);
        in.analysis.push_back(std::move(a));
      } catch (const Error& e) {
        in.notes.push_back(std::string("skipped: ") + e.what());
      }
    }
  }
  return in;
}

}  // namespace starcal::report
