#include "starcal/calibrate/shards_json.h"

#include <cmath>
#include <set>

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"

namespace starcal::calibrate {

namespace {

constexpr int kSchemaVersion = 1;

void RefuseUnknownKeys(const nlohmann::json& j, const std::set<std::string>& known, const std::string& source) {
  if (!j.is_object()) throw InputError(source, "not a JSON object");
  for (const auto& [key, value] : j.items())
    if (!known.count(key)) throw InputError(source, fmt::format("unknown key '{}'", key));
}

Eigen::VectorXd Vector(const JsonReader& r, const nlohmann::json& j, const std::string& key) {
  const std::vector<double> v = r.NumberArray(j, key, "");
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

void CheckVersion(const JsonReader& r, const nlohmann::json& j, const char* key, const std::string& source) {
  const int version = r.Integer(j, key, "");
  if (version != kSchemaVersion)
    throw InputError(source, fmt::format("'{}' is {}, this starcal reads version {}", key, version, kSchemaVersion));
}

}  // namespace

nlohmann::json ShardCameraJson(const ShardCamera& c, const nlohmann::json& extra) {
  nlohmann::json names = {"principal_point_u_mm", "principal_point_v_mm", "focal_length_mm"};
  for (Eigen::Index k = 3; k < c.parameters.size(); ++k) names.push_back(fmt::format("distortion_free_{}_um", k - 2));
  nlohmann::json j = {{"shard_camera", kSchemaVersion},
                      {"distortion_degree", c.distortion_degree},
                      {"parameters", std::vector<double>(c.parameters.data(), c.parameters.data() + c.parameters.size())},
                      {"parameter_names", names}};
  if (extra.is_object())
    for (const auto& [key, value] : extra.items()) j[key] = value;
  return j;
}

ShardCamera ShardCameraFromJson(const nlohmann::json& j, const std::string& source) {
  RefuseUnknownKeys(j, {"shard_camera", "distortion_degree", "parameters", "parameter_names", "sigma", "step",
                        "converged", "cost", "observations", "frames_used"},
                    source);
  const JsonReader r(source);
  CheckVersion(r, j, "shard_camera", source);
  ShardCamera c;
  c.distortion_degree = r.Integer(j, "distortion_degree", "");
  c.parameters = Vector(r, j, "parameters");
  if (c.parameters.size() < 3 || !c.parameters.allFinite() || !(c.parameters[2] > 0))
    throw InputError(source, "'parameters' must be finite [u0_mm, v0_mm, f_mm > 0, coefficients..]");
  return c;
}

nlohmann::json ShardReductionJson(const ShardReduction& s) {
  nlohmann::json information = nlohmann::json::array();
  for (Eigen::Index i = 0; i < s.information.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index k = 0; k < s.information.cols(); ++k) row.push_back(s.information(i, k));
    information.push_back(row);
  }
  return {{"shard_reduction", kSchemaVersion},
          {"distortion_degree", s.distortion_degree},
          {"information", information},
          {"gradient", std::vector<double>(s.gradient.data(), s.gradient.data() + s.gradient.size())},
          {"cost", s.cost},
          {"chi2", s.chi2},
          {"frames", s.frames},
          {"frames_used", s.frames_used},
          {"observations", s.observations},
          {"rejected", s.rejected},
          {"sigma_known", s.sigma_known}};
}

ShardReduction ShardReductionFromJson(const nlohmann::json& j, const std::string& source) {
  RefuseUnknownKeys(j, {"shard_reduction", "distortion_degree", "information", "gradient", "cost", "chi2", "frames",
                        "frames_used", "observations", "rejected", "sigma_known"},
                    source);
  const JsonReader r(source);
  CheckVersion(r, j, "shard_reduction", source);
  ShardReduction s;
  s.distortion_degree = r.Integer(j, "distortion_degree", "");
  s.gradient = Vector(r, j, "gradient");
  const Eigen::Index p = s.gradient.size();
  const nlohmann::json& info = r.Get(j, "information", "");
  if (!info.is_array() || static_cast<Eigen::Index>(info.size()) != p)
    throw InputError(source, fmt::format("'information' must be a {} x {} array of numbers", p, p));
  s.information.resize(p, p);
  for (Eigen::Index i = 0; i < p; ++i) {
    const nlohmann::json& row = info[i];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != p)
      throw InputError(source, fmt::format("'information' must be a {} x {} array of numbers", p, p));
    for (Eigen::Index k = 0; k < p; ++k) {
      if (!row[k].is_number()) throw InputError(source, fmt::format("'information' must be a {} x {} array of numbers", p, p));
      s.information(i, k) = row[k].get<double>();
    }
  }
  s.cost = r.Number(j, "cost", "");
  s.chi2 = r.Number(j, "chi2", "");
  s.frames = r.Integer(j, "frames", "");
  s.frames_used = r.Integer(j, "frames_used", "");
  s.observations = r.Integer(j, "observations", "");
  s.rejected = r.Integer(j, "rejected", "");
  const nlohmann::json& known = r.Get(j, "sigma_known", "");
  if (!known.is_boolean()) throw InputError(source, "'sigma_known' must be true or false");
  s.sigma_known = known.get<bool>();
  if (!s.information.allFinite() || !s.gradient.allFinite() || !std::isfinite(s.cost) || !std::isfinite(s.chi2))
    throw InputError(source, "not finite");
  if (s.frames < 0 || s.frames_used < 0 || s.observations < 0 || s.rejected < 0)
    throw InputError(source, "negative counts");
  return s;
}

}  // namespace starcal::calibrate
