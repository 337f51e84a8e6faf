#include "starcal/pipeline/resume.h"

#include <signal.h>

#include <cerrno>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>

#include "starcal/core/atomic_file.h"
#include "starcal/core/file_checksum.h"
#include "starcal/core/error.h"

namespace starcal::pipeline {

using nlohmann::json;

namespace {

constexpr int kCacheVersion = 3;  // 2: one file per batch of frames; 3: identification details

uint64_t Fnv1a64(const std::string& bytes, uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string HexKey(uint64_t h) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", static_cast<unsigned long long>(h));
  return buf;
}

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// An integer of type T from a cached JSON value: InputError unless it is a JSON integer within
// T's range (nlohmann's get<T>() casts a float such as 2e19 to T: undefined behaviour).
template <typename T>
T IntegerOf(const json& v, const std::string& source, const char* key) {
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u <= static_cast<uint64_t>(std::numeric_limits<T>::max())) return static_cast<T>(u);
  } else if (v.is_number_integer()) {
    const int64_t i = v.get<int64_t>();
    if (i >= static_cast<int64_t>(std::numeric_limits<T>::min()) && i <= static_cast<int64_t>(std::numeric_limits<T>::max()))
      return static_cast<T>(i);
  }
  throw InputError(source, std::string("bad cached frame: ") + key + " " + v.dump() + " is not an integer in range");
}
double NumberOr(const json& j, double fallback) { return j.is_null() ? fallback : j.get<double>(); }

// File name of a frame's cache entry: the id made safe for a file name plus its hash.
std::string EntryPath(const ResumeCache& cache, const std::string& frame_id) {
  std::string safe;
  for (char c : frame_id) safe += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  if (safe.size() > 64) safe.resize(64);
  return cache.folder + "/" + safe + "." + HexKey(Fnv1a64(frame_id)).substr(8) + ".json";
}

const std::string& InputPath(const series::FrameSpec& f) {
  return f.detections_path.empty() ? f.image_path : f.detections_path;
}

std::string InputChecksum(const series::FrameSpec& f) {
  try {
    return FileChecksum(InputPath(f));
  } catch (const Error&) {
    return "unreadable";
  }
}

// Input checksums of every frame, hashed in parallel (core/atomic_file.h).
std::vector<std::string> InputChecksums(const series::Manifest& m) {
  std::vector<std::string> paths;
  for (const auto& f : m.frames) paths.push_back(InputPath(f));
  std::vector<std::string> sums = FileChecksums(paths, 0, /*throw_on_error=*/false);
  for (auto& s : sums)
    if (s.empty()) s = "unreadable";
  return sums;
}

// A cached entry as read: the input checksum it was made from and its report (still JSON).
struct CachedEntry {
  std::string input_checksum;
  json report;
  std::string source;  // the file it came from
};

// Every entry of every readable cache file of this key, by frame id. A file holds the entries
// of one batch of frames: {"key": ..., "frames": [{"input_checksum": ..., "report": ...}, ...]}.
// Damaged files are ignored (their frames are identified again).
std::map<std::string, CachedEntry> ReadCacheEntries(const ResumeCache& cache) {
  std::map<std::string, CachedEntry> entries;
  std::error_code ec;
  for (const auto& file : std::filesystem::directory_iterator(cache.folder, ec)) {
    const std::string path = file.path().string();
    if (file.path().extension() != ".json" || path.find(".tmp.") != std::string::npos) continue;
    try {
      const json j = json::parse(ReadFile(path));
      if (j.at("key").get<std::string>() != cache.key) continue;
      for (const json& e : j.at("frames"))
        entries[e.at("report").at("frame_id").get<std::string>()] =
            CachedEntry{e.at("input_checksum").get<std::string>(), e.at("report"), path};
    } catch (const std::exception&) {
    }
  }
  return entries;
}

std::optional<calibrate::FrameReport> MatchEntry(const std::map<std::string, CachedEntry>& entries,
                                                 const series::FrameSpec& frame, const std::string& input_checksum) {
  const auto it = entries.find(frame.id);
  if (it == entries.end() || it->second.input_checksum != input_checksum) return std::nullopt;
  try {
    calibrate::FrameReport r = FrameReportFromJson(it->second.report, it->second.source);
    if (r.frame_id != frame.id) return std::nullopt;
    return r;
  } catch (const std::exception&) {
    return std::nullopt;  // damaged entry: identify the frame again
  }
}

// Writes the entries of one batch as one file (one fsync for the batch), named after its first frame.
void StoreBatch(const ResumeCache& cache, const std::vector<const series::FrameSpec*>& frames,
                const std::vector<std::string>& input_checksums, const std::vector<const calibrate::FrameReport*>& reports) {
  json list = json::array();
  for (size_t k = 0; k < frames.size(); ++k)
    list.push_back({{"input_checksum", input_checksums[k]}, {"report", FrameReportToJson(*reports[k])}});
  WriteFileAtomic(EntryPath(cache, frames.front()->id), json{{"key", cache.key}, {"frames", list}}.dump() + "\n");
}

}  // namespace

int RemoveStaleTemporaries(const std::string& folder) {
  int removed = 0;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    const size_t at = name.rfind(".tmp.");
    if (at == std::string::npos || at + 5 >= name.size()) continue;
    const std::string pid_text = name.substr(at + 5);
    if (pid_text.find_first_not_of("0123456789") != std::string::npos || pid_text.size() > 9) continue;
    const long pid = std::stol(pid_text);
    // A writer that is still alive owns its temporary file.
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) == 0) continue;
    if (pid > 0 && errno == EPERM) continue;
    std::error_code remove_ec;
    if (std::filesystem::remove(entry.path(), remove_ec)) ++removed;
  }
  return removed;
}

json FrameReportToJson(const calibrate::FrameReport& r) {
  const auto& id = r.identification;
  json stars = json::array();
  for (const auto& s : id.stars) {
    stars.push_back({s.detection_index, s.measured_px.x(), s.measured_px.y(), s.sigma_px, s.flux,
                     s.catalog_index, s.catalog_id, s.direction_icrs.x(), s.direction_icrs.y(),
                     s.direction_icrs.z(), Number(s.v_mag), Number(s.b_v), std::string(1, s.spectral_class),
                     Number(s.predicted_px.x()), Number(s.predicted_px.y())});
  }
  return {{"frame_id", r.frame_id}, {"series", r.series}, {"time_utc", r.time_utc},
          {"exposure_ms", r.exposure_ms}, {"temperatures_c", r.temperatures_c},
          {"stars_detected", r.stars_detected}, {"identification_rms_um", Number(r.identification_rms_um)},
          {"status", calibrate::FrameStatusName(r.status)}, {"reason", r.reason},
          {"false_match_probability", Number(r.false_match_probability)}, {"identified_by", r.identified_by},
          {"hint_note", r.hint_note}, {"parity", ParityName(r.parity)}, {"identification_ms", Number(r.identification_ms)},
          {"identification",
           {{"ok", id.ok}, {"reason", id.reason},
            {"cam_from_icrs", {id.cam_from_icrs.w(), id.cam_from_icrs.x(), id.cam_from_icrs.y(), id.cam_from_icrs.z()}},
            {"focal_length_mm", Number(id.focal_length_mm)}, {"residual_rms_px", Number(id.residual_rms_px)},
            {"stars_detected", id.stars_detected}, {"stars", stars}}}};
}

calibrate::FrameReport FrameReportFromJson(const json& j, const std::string& source) {
  try {
    calibrate::FrameReport r;
    r.frame_id = j.at("frame_id").get<std::string>();
    r.series = j.at("series").get<std::string>();
    r.time_utc = j.at("time_utc").get<std::string>();
    r.exposure_ms = j.at("exposure_ms").get<double>();
    r.temperatures_c = j.at("temperatures_c").get<std::map<std::string, double>>();
    r.stars_detected = IntegerOf<int>(j.at("stars_detected"), source, "stars_detected");
    r.identification_rms_um = NumberOr(j.at("identification_rms_um"), NAN);
    const std::string status = j.at("status").get<std::string>();
    const std::optional<calibrate::FrameStatus> known = calibrate::FrameStatusFromName(status);
    if (!known) throw InputError(source, "bad cached frame status '" + status + "'");
    r.status = *known;
    r.reason = j.at("reason").get<std::string>();
    r.false_match_probability = NumberOr(j.at("false_match_probability"), NAN);
    r.identified_by = j.at("identified_by").get<std::string>();
    r.hint_note = j.at("hint_note").get<std::string>();
    const std::string parity = j.at("parity").get<std::string>();
    if (parity != "normal" && parity != "flipped") throw InputError(source, "bad cached parity '" + parity + "'");
    r.parity = parity == "flipped" ? Parity::kFlipped : Parity::kNormal;
    r.identification_ms = NumberOr(j.at("identification_ms"), NAN);
    const json& id = j.at("identification");
    auto& out = r.identification;
    out.ok = id.at("ok").get<bool>();
    out.reason = id.at("reason").get<std::string>();
    const json& q = id.at("cam_from_icrs");
    out.cam_from_icrs = Eigen::Quaterniond(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(),
                                           q.at(3).get<double>());
    out.focal_length_mm = NumberOr(id.at("focal_length_mm"), NAN);
    out.residual_rms_px = NumberOr(id.at("residual_rms_px"), NAN);
    out.stars_detected = IntegerOf<int>(id.at("stars_detected"), source, "identification.stars_detected");
    for (const json& s : id.at("stars")) {
      if (!s.is_array() || s.size() != 15) throw InputError(source, "star entry must have 15 values");
      identify::StarObservation o;
      o.detection_index = IntegerOf<int>(s[0], source, "detection_index");
      o.measured_px = {s[1].get<double>(), s[2].get<double>()};
      o.sigma_px = s[3].get<double>();
      o.flux = s[4].get<double>();
      o.catalog_index = IntegerOf<uint32_t>(s[5], source, "catalog_index");
      o.catalog_id = IntegerOf<uint32_t>(s[6], source, "catalog_id");
      o.direction_icrs = {s[7].get<double>(), s[8].get<double>(), s[9].get<double>()};
      o.v_mag = static_cast<float>(NumberOr(s[10], NAN));
      o.b_v = static_cast<float>(NumberOr(s[11], NAN));
      const std::string c = s[12].get<std::string>();
      o.spectral_class = c.empty() ? '?' : c[0];
      o.predicted_px = {NumberOr(s[13], NAN), NumberOr(s[14], NAN)};
      out.stars.push_back(o);
    }
    return r;
  } catch (const json::exception& e) {
    throw InputError(source, std::string("bad cached frame: ") + e.what());
  }
}

ResumeCache OpenResumeCache(const std::string& out_dir, const std::string& manifest_path, const json& options) {
  ResumeCache cache;
  cache.folder = out_dir + "/.partial";
  const std::string seed = FileChecksum(manifest_path) + "\n" + options.dump() + "\n" +
                           std::to_string(kCacheVersion) + "\n" STARCAL_VERSION;
  cache.key = HexKey(Fnv1a64(seed));
  const std::string key_path = cache.folder + "/key";
  std::error_code ec;
  if (std::filesystem::exists(key_path, ec)) {
    std::string old;
    try {
      old = ReadFile(key_path);
    } catch (const Error&) {
    }
    if (old != cache.key + "\n") std::filesystem::remove_all(cache.folder, ec);
  }
  MakeDirectories(cache.folder);
  RemoveStaleTemporaries(out_dir);
  RemoveStaleTemporaries(cache.folder);
  if (!std::filesystem::exists(key_path, ec)) WriteFileAtomic(key_path, cache.key + "\n");
  return cache;
}

std::optional<calibrate::FrameReport> LoadCachedFrame(const ResumeCache& cache, const series::FrameSpec& frame) {
  return MatchEntry(ReadCacheEntries(cache), frame, InputChecksum(frame));
}

void StoreCachedFrame(const ResumeCache& cache, const series::FrameSpec& frame, const calibrate::FrameReport& r) {
  StoreBatch(cache, {&frame}, {InputChecksum(frame)}, {&r});
}

void RemoveResumeCache(const ResumeCache& cache) {
  std::error_code ec;
  std::filesystem::remove_all(cache.folder, ec);
  if (ec) throw Error(cache.folder + ": cannot remove the resume cache: " + ec.message());
}

std::vector<calibrate::FrameReport> IdentifyFramesResumable(const series::Manifest& m, const catalog::Catalog& cat,
                                                            const IdentifyOptions& options, const ResumeCache& cache,
                                                            int batch_frames, int* reused, const Progress& progress,
                                                            IdentifyOutcome* outcome) {
  if (batch_frames < 1) throw OptionsError("identify: resume batch must be >= 1 frame");
  CheckDetectionOptionsApply(m, options);  // also when every frame comes from the cache
  const int n = static_cast<int>(m.frames.size());
  std::vector<calibrate::FrameReport> out(n);
  std::vector<int> todo;
  const std::vector<std::string> checksums = InputChecksums(m);
  {
    const auto entries = ReadCacheEntries(cache);
    for (int i = 0; i < n; ++i) {
      auto cached = MatchEntry(entries, m.frames[i], checksums[i]);
      if (cached) {
        out[i] = std::move(*cached);
      } else {
        todo.push_back(i);
      }
    }
  }
  if (reused) *reused = n - static_cast<int>(todo.size());
  int done = n - static_cast<int>(todo.size());
  if (progress) progress(done, n);
  // The series detection (hot-pixel map) over all frames; the batches identify its detections.
  std::optional<DetectedSeries> detected;
  IdentifyOptions batch_options = options;
  if (NeedsSeriesDetection(m, options.hot_pixel_map, options.fixed_pattern)) {
    detected = DetectSeriesForIdentification(m, options);
    if (outcome != nullptr) outcome->masks = detected->masks;
    batch_options.detection_options_given.clear();  // checked above; the batches hold detections
  }
  // One set of pattern databases for every batch (read or built when a frame first needs them).
  const bool own_databases = !batch_options.lis_databases;
  if (own_databases)
    batch_options.lis_databases = std::make_shared<SeriesLisDatabases>(m, cat, options.pattern_database_path);

  for (size_t start = 0; start < todo.size(); start += batch_frames) {
    series::Manifest batch = m;
    batch.frames.clear();
    const size_t end = std::min(todo.size(), start + batch_frames);
    std::vector<int> identified_in_batch;  // indices into todo of the frames identified
    for (size_t k = start; k < end; ++k) {
      if (detected && detected->failed[todo[k]]) {
        out[todo[k]] = *detected->failed[todo[k]];
        continue;
      }
      batch.frames.push_back(detected ? detected->manifest.frames[todo[k]] : m.frames[todo[k]]);
      identified_in_batch.push_back(static_cast<int>(k));
    }
    // The series' focal prior (IdentifyOptions::lis_focal_prior_mm): the f of the first frame
    // before this batch, in manifest order, identified lost in space; else the batch finds it.
    if (options.lis_focal_prior_mm == 0.0) {
      batch_options.lis_focal_prior_mm = 0.0;
      for (int i = 0; i < todo[start]; ++i)
        if (out[i].status == calibrate::FrameStatus::kOk && out[i].identified_by == "lost_in_space") {
          batch_options.lis_focal_prior_mm = out[i].identification.focal_length_mm;
          break;
        }
    }
    const auto reports = batch.frames.empty() ? std::vector<calibrate::FrameReport>()
                                              : IdentifyFrames(batch, cat, batch_options);
    for (size_t j = 0; j < identified_in_batch.size(); ++j) out[todo[identified_in_batch[j]]] = reports[j];
    std::vector<const series::FrameSpec*> specs;
    std::vector<std::string> sums;
    std::vector<const calibrate::FrameReport*> stored;
    for (size_t k = start; k < end; ++k) {
      specs.push_back(&m.frames[todo[k]]);
      sums.push_back(checksums[todo[k]]);
      stored.push_back(&out[todo[k]]);
    }
    StoreBatch(cache, specs, sums, stored);
    done += static_cast<int>(end - start);
    if (progress) progress(done, n);
  }
  if (outcome != nullptr && own_databases)  // (none unless a frame needed the databases)
    outcome->warnings.insert(outcome->warnings.end(), batch_options.lis_databases->warnings().begin(),
                             batch_options.lis_databases->warnings().end());
  return out;
}

}  // namespace starcal::pipeline
