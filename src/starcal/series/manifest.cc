#include "starcal/series/manifest.h"

#include <cerrno>
#include <filesystem>
#include <set>

#include <fmt/format.h>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/input_file.h"
#include "starcal/core/units.h"
#include "starcal/image/fixed_pattern.h"
#include "starcal/series/manifest_keys.h"

namespace starcal::series {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Reader of one JSON object with key paths for error messages.
class Node {
 public:
  Node(const json& j, std::string where, const std::string& source)
      : j_(j), where_(std::move(where)), source_(source) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& problem) const {
    throw InputError(source_, fmt::format("{}{}: {}", where_, key, problem));
  }
  bool Has(const std::string& key) const {
    return j_.is_object() && j_.contains(key) && !j_.at(key).is_null();
  }
  const json& Get(const std::string& key) const {
    if (!Has(key)) Fail(key, "missing");
    return j_.at(key);
  }
  double Number(const std::string& key) const {
    const json& v = Get(key);
    if (!v.is_number()) Fail(key, "not a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) Fail(key, "not a finite number");
    return d;
  }
  double Number(const std::string& key, double fallback) const {
    return Has(key) ? Number(key) : fallback;
  }
  // A finite number in [low, high]; `what` explains the range in the message.
  double InRange(const std::string& key, double low, double high, const std::string& unit) const {
    const double d = Number(key);
    if (!(d >= low && d <= high)) Fail(key, fmt::format("{} is outside [{}, {}]{}", d, low, high, unit));
    return d;
  }
  double InRange(const std::string& key, double low, double high, const std::string& unit, double fallback) const {
    return Has(key) ? InRange(key, low, high, unit) : fallback;
  }
  double Positive(const std::string& key) const {
    const double d = Number(key);
    if (!(d > 0)) Fail(key, fmt::format("must be positive, got {}", d));
    return d;
  }
  int PositiveInt(const std::string& key) const {
    const json& v = Get(key);
    if (!v.is_number_integer() || v.get<long long>() <= 0 || v.get<long long>() > 1000000)
      Fail(key, "must be a positive whole number");
    return v.get<int>();
  }
  std::string String(const std::string& key) const {
    const json& v = Get(key);
    if (!v.is_string()) Fail(key, "not a string");
    return v.get<std::string>();
  }
  std::string String(const std::string& key, const std::string& fallback) const {
    return Has(key) ? String(key) : fallback;
  }
  Node Child(const std::string& key) const {
    const json& v = Get(key);
    if (!v.is_object()) Fail(key, "not an object");
    return Node(v, where_ + key + ".", source_);
  }
  Eigen::Vector3d Vector3(const std::string& key) const {
    const json& v = Get(key);
    if (!v.is_array() || v.size() != 3) Fail(key, "must be an array of 3 numbers");
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      if (!v[i].is_number()) Fail(key, "must be an array of 3 numbers");
      out[i] = v[i].get<double>();
    }
    if (!(out.norm() < 299792.458)) Fail(key, "must be slower than light (km/s)");
    return out;
  }
  const json& raw() const { return j_; }
  const std::string& where() const { return where_; }

 private:
  const json& j_;
  std::string where_;
  const std::string& source_;
};

std::string Resolve(const std::string& folder, const std::string& p) {
  if (p.empty()) return p;
  fs::path path(p);
  if (path.is_absolute()) return path.lexically_normal().string();
  return (fs::path(folder) / path).lexically_normal().string();
}

// Fails unless the file named by `key` is a readable regular file (no folder, FIFO, device,
// broken link or symlink loop: core/atomic_file.h's CheckInputFile).
void CheckFrameFile(const Node& n, const std::string& key, const std::string& path) {
  try {
    CheckInputFile(path);
  } catch (const InputError& e) {
    n.Fail(key, fmt::format("'{}' {}", path, e.problem()));
  }
}

Parity ParseParity(const Node& n, const std::string& key) {
  const std::string s = n.String(key, "auto");
  if (s == "normal") return Parity::kNormal;
  if (s == "flipped") return Parity::kFlipped;
  if (s == "auto") return Parity::kAuto;
  n.Fail(key, fmt::format("'{}' is not one of normal, flipped, auto", s));
}

}  // namespace

std::pair<double, double> FocalSearchRangeMm(const CameraSpec& camera) {
  if (camera.focal_length_mm) return {*camera.focal_length_mm * 0.9, *camera.focal_length_mm * 1.1};
  if (camera.focal_length_range_mm) return *camera.focal_length_range_mm;
  const double half_width_mm = 0.5 * camera.width_px * camera.pixel_pitch_um * 1e-3;
  return {half_width_mm / std::tan(0.5 * kSearchMaxFovDeg * kDegToRad),
          half_width_mm / std::tan(0.5 * kSearchMinFovDeg * kDegToRad)};
}

double StartingFocalLengthMm(const CameraSpec& camera) {
  if (camera.focal_length_mm) return *camera.focal_length_mm;
  const auto [lo, hi] = FocalSearchRangeMm(camera);
  return std::sqrt(lo * hi);
}

Manifest ParseManifest(const std::string& text, const std::string& source,
                       const std::string& folder, const ManifestOptions& options) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 5e320
    throw InputError(source, fmt::format("not valid JSON: {}", e.what()));
  }
  if (!root.is_object()) throw InputError(source, "the manifest must be a JSON object");
  Manifest m;
  m.path = source;
  m.folder = folder;
  const Node top(root, "", source);
  auto check_keys = [&](const Node& n, ManifestObject kind) {
    CheckManifestKeys(n.raw(), kind, n.where(), source, options.lenient, &m.warnings);
  };
  check_keys(top, ManifestObject::kTop);

  const Node cam = top.Child("camera");
  check_keys(cam, ManifestObject::kCamera);
  m.camera.width_px = cam.PositiveInt("width_px");
  m.camera.height_px = cam.PositiveInt("height_px");
  m.camera.pixel_pitch_um = cam.Positive("pixel_pitch_um");
  if (m.camera.pixel_pitch_um > 1000) cam.Fail("pixel_pitch_um", fmt::format("{} um is not a pixel pitch (over 1 mm)", m.camera.pixel_pitch_um));
  if (cam.Has("focal_length_range_mm") && cam.Has("focal_length_mm"))
    cam.Fail("focal_length_range_mm", "conflicts with 'focal_length_mm' (give one of them)");
  if (cam.Has("channel")) {
    const std::string name = cam.String("channel");
    const std::optional<image::ColourChannel> channel = image::ColourChannelFromName(name);
    if (!channel) cam.Fail("channel", fmt::format("'{}' is not one of sum, red, green, blue", name));
    m.camera.channel = *channel;
  }
  if (cam.Has("dark_frame")) {  // any image format, the sensor's size; subtracted before detection
    m.camera.dark_frame_path = Resolve(folder, cam.String("dark_frame"));
    CheckFrameFile(cam, "dark_frame", m.camera.dark_frame_path);
    try {
      m.camera.dark_frame = std::make_shared<const image::Image>(image::ReadDarkFrame(
          m.camera.dark_frame_path, m.camera.width_px, m.camera.height_px, image::ReadOptions{m.camera.channel}));
    } catch (const InputError& e) {  // "m.json: camera.dark_frame: 'f': dark frame is 10 x 12 px, ..."
      cam.Fail("dark_frame", fmt::format("'{}': {}", m.camera.dark_frame_path, e.problem()));
    }
  }
  if (cam.Has("bad_pixel_mask")) {  // a FITS or PNG of the sensor's size, non-zero where bad
    m.camera.bad_pixel_mask_path = Resolve(folder, cam.String("bad_pixel_mask"));
    CheckFrameFile(cam, "bad_pixel_mask", m.camera.bad_pixel_mask_path);
    try {
      m.camera.bad_pixel_mask = std::make_shared<const image::PixelMask>(
          image::ReadPixelMask(m.camera.bad_pixel_mask_path, m.camera.width_px, m.camera.height_px));
    } catch (const InputError& e) {  // named by key and file: "m.json: camera.bad_pixel_mask: 'f' ..."
      cam.Fail("bad_pixel_mask", fmt::format("'{}': {}", m.camera.bad_pixel_mask_path, e.problem()));
    }
  }
  auto check_focal = [&](const char* key, double f_mm) {
    if (!(f_mm > 0 && f_mm <= 100000))  // a 100 m focal length is no star camera
      cam.Fail(key, fmt::format("{} mm is outside (0, 100000] mm", f_mm));
  };
  if (cam.Has("focal_length_mm")) {
    m.camera.focal_length_mm = cam.Positive("focal_length_mm");
    check_focal("focal_length_mm", *m.camera.focal_length_mm);
  } else if (cam.Has("focal_length_range_mm")) {
    const json& v = cam.Get("focal_length_range_mm");
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      cam.Fail("focal_length_range_mm", "must be an array of 2 numbers [min, max] (mm)");
    const double lo = v[0].get<double>(), hi = v[1].get<double>();
    check_focal("focal_length_range_mm", lo);
    check_focal("focal_length_range_mm", hi);
    if (!(lo < hi)) cam.Fail("focal_length_range_mm", fmt::format("min {} mm must be below max {} mm", lo, hi));
    m.camera.focal_length_range_mm = std::make_pair(lo, hi);
  }
  m.camera.parity = ParseParity(cam, "parity");

  if (top.Has("site")) {
    const Node site = top.Child("site");
    check_keys(site, ManifestObject::kSite);
    astrometry::Site s;
    s.latitude_deg = site.Number("latitude_deg");
    s.longitude_deg = site.InRange("longitude_deg", -360, 360, " deg");
    s.height_m = site.InRange("height_m", -500, 100000, " m", 0.0);
    s.pressure_hpa = site.Number("pressure_hpa", s.pressure_hpa);
    s.temperature_c = site.InRange("temperature_c", -100, 100, " C", s.temperature_c);
    s.relative_humidity = site.Number("relative_humidity", s.relative_humidity);
    s.wavelength_um = site.Number("wavelength_um", s.wavelength_um);
    if (std::abs(s.latitude_deg) > 90) site.Fail("latitude_deg", "outside [-90, 90]");
    if (s.pressure_hpa < 0 || s.pressure_hpa > 1200) site.Fail("pressure_hpa", "outside [0, 1200]");
    if (s.relative_humidity < 0 || s.relative_humidity > 1)
      site.Fail("relative_humidity", "outside [0, 1] (a fraction, not percent)");
    if (s.wavelength_um < 0.3 || s.wavelength_um > 2.0) site.Fail("wavelength_um", "outside [0.3, 2] um");
    m.site = s;
  }
  if (top.Has("velocity_km_s")) m.velocity_km_s = top.Vector3("velocity_km_s");

  if (top.Has("catalog")) {
    const Node cat = top.Child("catalog");
    check_keys(cat, ManifestObject::kCatalog);
    m.catalog.path = Resolve(folder, cat.String("path", ""));
    m.catalog.format = cat.String("format", "auto");
    m.catalog.join_path = Resolve(folder, cat.String("join_path", ""));
    // Brighter than V = 2 the whole sky has ~50 stars: nothing could be identified.
    m.catalog.max_magnitude = cat.InRange("max_magnitude", 2, 20, " (faintest V magnitude kept)", 9.0);
    static const std::set<std::string> kFormats = {"auto", "stellarium", "hip_main", "hip2"};
    if (!kFormats.count(m.catalog.format))
      cat.Fail("format", fmt::format("unknown catalogue format '{}' (auto, stellarium, hip_main, hip2)",
                                     m.catalog.format));
    if (!m.catalog.path.empty()) {  // a file or a folder (Stellarium's)
      std::error_code ec;
      const fs::file_status status = fs::status(m.catalog.path, ec);
      if (ec.value() == ELOOP) cat.Fail("path", fmt::format("'{}' is a symlink loop", m.catalog.path));
      if (ec || !fs::exists(status)) cat.Fail("path", fmt::format("'{}' does not exist", m.catalog.path));
      if (!fs::is_directory(status)) CheckFrameFile(cat, "path", m.catalog.path);
    }
    if (!m.catalog.join_path.empty()) CheckFrameFile(cat, "join_path", m.catalog.join_path);
  }

  // A design manifest (`plan --design`) gives no frames: the design proposes them.
  static const json kNoFrames = json::array();
  if (options.frame_data == FrameData::kDesign && top.Has("frames") && !top.Get("frames").empty())
    top.Fail("frames", "a design manifest gives none: plan --design proposes the frames");
  const json& frames = options.frame_data == FrameData::kDesign && !top.Has("frames") ? kNoFrames : top.Get("frames");
  if (!frames.is_array()) top.Fail("frames", "not an array");
  if (frames.empty() && options.frame_data != FrameData::kDesign) top.Fail("frames", "no frames");
  std::set<std::string> ids;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i].is_object()) top.Fail(fmt::format("frames[{}]", i), "not an object");
    const Node fr(frames[i], fmt::format("frames[{}].", i), source);
    check_keys(fr, ManifestObject::kFrame);
    FrameSpec f;
    f.id = fr.String("id");
    if (!ids.insert(f.id).second) fr.Fail("id", fmt::format("duplicate frame id '{}'", f.id));
    f.series = fr.String("series", "series");
    try {
      f.time = astrometry::ParseUtc(fr.String("time_utc"));
    } catch (const InputError& e) {
      fr.Fail("time_utc", e.problem());
    }
    f.exposure_ms = fr.InRange("exposure_ms", 0, 86400000, " ms (0 = unknown)", 0.0);
    if (fr.Has("temperatures_c")) {
      const json& t = fr.Get("temperatures_c");
      if (!t.is_object()) fr.Fail("temperatures_c", "not an object of sensor: value");
      for (auto it = t.begin(); it != t.end(); ++it) {
        if (!it->is_number()) fr.Fail("temperatures_c." + it.key(), "not a number");
        if (!(it->get<double>() >= -273.15 && it->get<double>() <= 1000))
          fr.Fail("temperatures_c." + it.key(), fmt::format("{} C is outside [-273.15, 1000] C", it->get<double>()));
        f.temperatures_c[it.key()] = it->get<double>();
      }
    }
    if (fr.Has("platform_angle_deg")) f.platform_angle_deg = fr.InRange("platform_angle_deg", -3600, 3600, " deg");
    if (fr.Has("pointing_hint")) {
      const Node h = fr.Child("pointing_hint");
      check_keys(h, ManifestObject::kPointingHint);
      Pointing p;
      p.ra_rad = h.InRange("ra_deg", -360, 720, " deg") * kDegToRad;
      p.dec_rad = h.Number("dec_deg") * kDegToRad;
      p.roll_rad = h.InRange("roll_deg", -360, 720, " deg", 0.0) * kDegToRad;
      f.pointing_hint_has_roll = h.Has("roll_deg");
      if (std::abs(p.dec_rad) > kPi / 2) h.Fail("dec_deg", "outside [-90, 90]");
      f.pointing_hint = p;
    }
    if (fr.Has("velocity_km_s")) f.velocity_km_s = fr.Vector3("velocity_km_s");
    else f.velocity_km_s = m.velocity_km_s;
    if (fr.Has("image")) f.image_path = Resolve(folder, fr.String("image"));
    if (fr.Has("detections")) f.detections_path = Resolve(folder, fr.String("detections"));
    if (options.frame_data == FrameData::kPlanned) {
      if (!f.image_path.empty() || !f.detections_path.empty())
        fr.Fail(f.image_path.empty() ? "detections" : "image", "a planned frame has no image or detections");
      if (!f.pointing_hint) fr.Fail("pointing_hint", "missing (a planned frame needs its pointing)");
    } else if (f.image_path.empty() && f.detections_path.empty() && options.frame_data != FrameData::kInMemory) {
      fr.Fail("image", "the frame has neither 'image' nor 'detections'");
    }
    if (!f.image_path.empty() && !f.detections_path.empty())
      fr.Fail("detections", "conflicts with 'image' (a frame gives one of them)");
    if (!f.image_path.empty()) CheckFrameFile(fr, "image", f.image_path);
    if (!f.detections_path.empty()) CheckFrameFile(fr, "detections", f.detections_path);
    m.frames.push_back(std::move(f));
  }
  for (auto it = root.begin(); it != root.end(); ++it)  // free-text keys, and unknown ones under lenient
    if (it.key() != "camera" && it.key() != "site" && it.key() != "catalog" &&
        it.key() != "frames" && it.key() != "velocity_km_s")
      m.extra[it.key()] = *it;
  return m;
}

Manifest ReadManifest(const std::string& path, const ManifestOptions& options) {
  const std::string text = ReadFile(path);
  std::string folder = fs::path(path).parent_path().string();
  if (folder.empty()) folder = ".";
  return ParseManifest(text, path, fs::absolute(folder).lexically_normal().string(), options);
}

namespace {
std::string RelativeTo(const std::string& p, const std::string& folder) {
  if (p.empty()) return p;
  const fs::path rel = fs::path(p).lexically_relative(folder);
  if (!rel.empty() && rel.begin()->string() != "..") return rel.string();
  return p;
}
}  // namespace

json ManifestToJson(const Manifest& m, const std::string& folder) {
  json j;
  j["camera"] = {{"width_px", m.camera.width_px},
                 {"height_px", m.camera.height_px},
                 {"pixel_pitch_um", m.camera.pixel_pitch_um},
                 {"parity", ParityName(m.camera.parity)}};
  if (m.camera.focal_length_mm) j["camera"]["focal_length_mm"] = *m.camera.focal_length_mm;
  if (!m.camera.bad_pixel_mask_path.empty())
    j["camera"]["bad_pixel_mask"] = RelativeTo(m.camera.bad_pixel_mask_path, folder);
  if (!m.camera.dark_frame_path.empty()) j["camera"]["dark_frame"] = RelativeTo(m.camera.dark_frame_path, folder);
  if (m.camera.channel != image::ColourChannel::kSum) j["camera"]["channel"] = image::ColourChannelName(m.camera.channel);
  if (m.camera.focal_length_range_mm)
    j["camera"]["focal_length_range_mm"] = {m.camera.focal_length_range_mm->first,
                                            m.camera.focal_length_range_mm->second};
  if (m.site) {
    const auto& s = *m.site;
    j["site"] = {{"latitude_deg", s.latitude_deg},   {"longitude_deg", s.longitude_deg},
                 {"height_m", s.height_m},           {"pressure_hpa", s.pressure_hpa},
                 {"temperature_c", s.temperature_c}, {"relative_humidity", s.relative_humidity},
                 {"wavelength_um", s.wavelength_um}};
  } else {
    j["site"] = nullptr;
  }
  j["catalog"] = {{"path", RelativeTo(m.catalog.path, folder)},
                  {"format", m.catalog.format},
                  {"max_magnitude", m.catalog.max_magnitude}};
  if (!m.catalog.join_path.empty()) j["catalog"]["join_path"] = RelativeTo(m.catalog.join_path, folder);
  json frames = json::array();
  for (const auto& f : m.frames) {
    json fj = {{"id", f.id}, {"series", f.series}, {"time_utc", f.time.iso},
               {"exposure_ms", f.exposure_ms}};
    if (!f.temperatures_c.empty()) fj["temperatures_c"] = f.temperatures_c;
    if (f.platform_angle_deg) fj["platform_angle_deg"] = *f.platform_angle_deg;
    if (f.pointing_hint)
      fj["pointing_hint"] = {{"ra_deg", f.pointing_hint->ra_rad * kRadToDeg},
                             {"dec_deg", f.pointing_hint->dec_rad * kRadToDeg},
                             {"roll_deg", f.pointing_hint->roll_rad * kRadToDeg}};
    if (f.pointing_hint && !f.pointing_hint_has_roll) fj["pointing_hint"].erase("roll_deg");
    if (f.velocity_km_s && (!m.velocity_km_s || *f.velocity_km_s != *m.velocity_km_s))
      fj["velocity_km_s"] = {(*f.velocity_km_s)[0], (*f.velocity_km_s)[1], (*f.velocity_km_s)[2]};
    if (!f.image_path.empty()) fj["image"] = RelativeTo(f.image_path, folder);
    if (!f.detections_path.empty()) fj["detections"] = RelativeTo(f.detections_path, folder);
    frames.push_back(fj);
  }
  if (m.velocity_km_s) j["velocity_km_s"] = {(*m.velocity_km_s)[0], (*m.velocity_km_s)[1], (*m.velocity_km_s)[2]};
  j["frames"] = frames;
  for (auto it = m.extra.begin(); it != m.extra.end(); ++it) j[it.key()] = *it;
  return j;
}

FrameStarsSource StarsSourceOf(const FrameSpec& frame) {
  const int given = (frame.detections != nullptr) + !frame.detections_path.empty() + (frame.image != nullptr) +
                    !frame.image_path.empty();
  if (given != 1)
    throw InputError("frame " + frame.id, given == 0 ? "gives no stars (detections or an image)"
                                                     : "gives more than one of detections and image");
  if (frame.detections) return FrameStarsSource::kDetections;
  if (!frame.detections_path.empty()) return FrameStarsSource::kDetectionsFile;
  if (frame.image) return FrameStarsSource::kImage;
  return FrameStarsSource::kImageFile;
}

}  // namespace starcal::series
