#include "starcal/calibration/ground_models.h"

#include <cmath>

#include "starcal/calibration/calibration_schema.h"
#include "starcal/core/json_reader.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"

namespace starcal {
namespace {

namespace R = schema::refraction;
namespace P = schema::pixel_phase;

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
  std::vector<double> v = reader.NumberArray(block, key, P::kBlock);
  if (v.size() > static_cast<size_t>(kMaxPixelPhaseHarmonics))
    reader.Fail(JsonReader::Join(P::kBlock, key), "has more than 16 harmonics");
  for (double x : v)
    if (!std::isfinite(x)) reader.Fail(JsonReader::Join(P::kBlock, key), "must be finite");
  return v;
}

}  // namespace

GroundModels GroundModelsFromJson(const nlohmann::json& calibration, const std::string& source) {
  const JsonReader reader(source);
  GroundModels out;
  if (!calibration.is_object()) reader.Fail("(top level)", "is not a JSON object");
  if (calibration.contains(R::kBlock)) {
    const nlohmann::json& r = calibration[R::kBlock];
    const double ra = Finite(reader, r, R::kZenithRaDeg, R::kBlock);
    const double dec = Finite(reader, r, R::kZenithDecDeg, R::kBlock);
    if (std::abs(dec) > 90.0) reader.Fail(JsonReader::Join(R::kBlock, R::kZenithDecDeg), "must lie in [-90, 90]");
    RefractionEstimate& e = out.refraction;
    e.estimated = true;
    e.zenith_icrs = UnitVectorFromRaDec(ra * kDegToRad, dec * kDegToRad);
    e.a_rad = Finite(reader, r, R::kAArcsec, R::kBlock) * kArcsecToRad;
    e.b_rad = OptionalNumber(reader, r, R::kBArcsec, R::kBlock) * kArcsecToRad;
    e.sigma_a_rad = OptionalNumber(reader, r, R::kASigmaArcsec, R::kBlock) * kArcsecToRad;
    e.sigma_b_rad = OptionalNumber(reader, r, R::kBSigmaArcsec, R::kBlock) * kArcsecToRad;
    e.sigma_zenith_rad = OptionalNumber(reader, r, R::kZenithSigmaDeg, R::kBlock) * kDegToRad;
  }
  if (calibration.contains(P::kBlock)) {
    const nlohmann::json& p = calibration[P::kBlock];
    PixelPhaseCorrection& c = out.pixel_phase;
    c.estimated = true;
    c.x_sin_px = Harmonics(reader, p, P::kXSinPx, true);
    c.y_sin_px = Harmonics(reader, p, P::kYSinPx, true);
    c.x_sigma_px = Harmonics(reader, p, P::kXSigmaPx, false);
    c.y_sigma_px = Harmonics(reader, p, P::kYSigmaPx, false);
  }
  return out;
}

}  // namespace starcal
