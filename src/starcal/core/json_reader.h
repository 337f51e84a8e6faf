#pragma once
// Reading keys of a parsed JSON document with errors that name the file and the key path
// (e.g. "calibration.json: 'refraction.a_arcsec' must be a number").
#include <Eigen/Core>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"

namespace starcal {

// The JSON document in the file at `path`; InputError(path, "not valid JSON: ...") when it does
// not parse (and ReadFile's error when it cannot be read).
inline nlohmann::json ReadJsonFile(const std::string& path) {
  try {
    return nlohmann::json::parse(ReadFile(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string("not valid JSON: ") + e.what());
  }
}

// Every failure throws InputError(source, "'<key path>' <problem>").
class JsonReader {
 public:
  explicit JsonReader(const std::string& source) : source_(source) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& problem) const {
    throw InputError(source_, "'" + path + "' " + problem);
  }
  // object[key]; `path` is the object's own key path ("" at the top).
  const nlohmann::json& Get(const nlohmann::json& object, const std::string& key, const std::string& path) const {
    if (!object.is_object()) Fail(path, "is not a JSON object");
    const auto it = object.find(key);
    if (it == object.end()) Fail(Join(path, key), "is missing");
    return *it;
  }
  double Number(const nlohmann::json& object, const std::string& key, const std::string& path) const {
    const nlohmann::json& value = Get(object, key, path);
    if (!value.is_number()) Fail(Join(path, key), "must be a number");
    return value.get<double>();
  }
  int Integer(const nlohmann::json& object, const std::string& key, const std::string& path) const {
    const nlohmann::json& value = Get(object, key, path);
    if (!value.is_number_integer()) Fail(Join(path, key), "must be an integer");
    return value.get<int>();
  }
  std::string String(const nlohmann::json& object, const std::string& key, const std::string& path) const {
    const nlohmann::json& value = Get(object, key, path);
    if (!value.is_string()) Fail(Join(path, key), "must be a string");
    return value.get<std::string>();
  }
  Eigen::Vector2d NumberPair(const nlohmann::json& object, const std::string& key, const std::string& path) const {
    const nlohmann::json& value = Get(object, key, path);
    if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number())
      Fail(Join(path, key), "must be an array of two numbers");
    return Eigen::Vector2d(value[0].get<double>(), value[1].get<double>());
  }
  // An array of numbers (any length, possibly empty).
  std::vector<double> NumberArray(const nlohmann::json& object, const std::string& key, const std::string& path) const {
    const nlohmann::json& value = Get(object, key, path);
    if (!value.is_array()) Fail(Join(path, key), "must be an array of numbers");
    std::vector<double> out;
    for (const auto& v : value) {
      if (!v.is_number()) Fail(Join(path, key), "must be an array of numbers");
      out.push_back(v.get<double>());
    }
    return out;
  }
  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string source_;
};

}  // namespace starcal
