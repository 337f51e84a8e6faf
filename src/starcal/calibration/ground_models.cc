#include "starcal/calibration/ground_models.h"

#include <cmath>

#include "starcal/core/json_reader.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"

namespace starcal {
namespace {

constexpr int kMaxPixelPhaseHarmonics = 16;  // what PixelPhaseCorrection::CorrectPx evaluates

double Finite(const JsonReader& reader, const nlohmann::json& block, const char* key, const char* path) {
  const double v = reader.Number(block, key, path);
  if (!std::isfinite(v)) reader.Fail(JsonReader::Join(path, key), "must be finite");
  return v;
}

// An optional number (0 when absent).
double OptionalNumber(const JsonReader& reader, const nlohmann::json& block, const char* key, const char* path) {
  return block.contains(key) ? Finite(reader, block, key, path) : 0.0;
}

std::vector<double> Harmonics(const JsonReader& reader, const nlohmann::json& block, const char* key,
                              bool required) {
  if (!required && !block.contains(key)) return {};
  std::vector<double> v = reader.NumberArray(block, key, "pixel_phase");
  if (v.size() > static_cast<size_t>(kMaxPixelPhaseHarmonics))
    reader.Fail(JsonReader::Join("pixel_phase", key), "has more than 16 harmonics");
  for (double x : v)
    if (!std::isfinite(x)) reader.Fail(JsonReader::Join("pixel_phase", key), "must be finite");
  return v;
}

}  // namespace

GroundModels GroundModelsFromJson(const nlohmann::json& calibration, const std::string& source) {
  const JsonReader reader(source);
  GroundModels out;
  if (!calibration.is_object()) reader.Fail("(top level)", "is not a JSON object");
  if (calibration.contains("refraction")) {
    const nlohmann::json& r = calibration["refraction"];
    const double ra = Finite(reader, r, "zenith_ra_deg", "refraction");
    const double dec = Finite(reader, r, "zenith_dec_deg", "refraction");
    if (std::abs(dec) > 90.0) reader.Fail("refraction.zenith_dec_deg", "must lie in [-90, 90]");
    RefractionEstimate& e = out.refraction;
    e.estimated = true;
    e.zenith_icrs = UnitVectorFromRaDec(ra * kDegToRad, dec * kDegToRad);
    e.a_rad = Finite(reader, r, "a_arcsec", "refraction") * kArcsecToRad;
    e.b_rad = OptionalNumber(reader, r, "b_arcsec", "refraction") * kArcsecToRad;
    e.sigma_a_rad = OptionalNumber(reader, r, "a_sigma_arcsec", "refraction") * kArcsecToRad;
    e.sigma_b_rad = OptionalNumber(reader, r, "b_sigma_arcsec", "refraction") * kArcsecToRad;
    e.sigma_zenith_rad = OptionalNumber(reader, r, "zenith_sigma_deg", "refraction") * kDegToRad;
  }
  if (calibration.contains("pixel_phase")) {
    const nlohmann::json& p = calibration["pixel_phase"];
    PixelPhaseCorrection& c = out.pixel_phase;
    c.estimated = true;
    c.x_sin_px = Harmonics(reader, p, "x_sin_px", true);
    c.y_sin_px = Harmonics(reader, p, "y_sin_px", true);
    c.x_sigma_px = Harmonics(reader, p, "x_sigma_px", false);
    c.y_sigma_px = Harmonics(reader, p, "y_sigma_px", false);
  }
  return out;
}

}  // namespace starcal
