// libFuzzer target for the resume cache of `starcal run` (<out>/.partial/*.json, read by
// pipeline::LoadCachedFrame): each input is written as the one cache file of a scratch cache
// folder and frame "f001" is looked up in it, as a resumed run does. The input's key must be
// fuzz::kResumeKey and its input_checksum that of fuzz::kResumeFrameInput (the seeds, fuzz/make_seeds.cc, have
// both). A cached report that is reused must survive FrameReportToJson -> FrameReportFromJson;
// every report of the file is also read directly by FrameReportFromJson, whose failure must be
// a starcal::Error. (LoadCachedFrame itself ignores a damaged file: it returns nullopt.)
#include <sys/stat.h>

#include <cstdint>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz_support.h"
#include "starcal/core/error.h"
#include "starcal/pipeline/resume.h"

namespace {

void CheckReport(const nlohmann::json& report) {
  using namespace starcal;
  try {
    const calibrate::FrameReport r = pipeline::FrameReportFromJson(report, "fuzz.json");
    pipeline::FrameReportFromJson(pipeline::FrameReportToJson(r), "roundtrip.json");
  } catch (const Error& e) {
    if (e.what()[0] == '\0') std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace starcal;
  static const std::string folder = [] {
    const std::string f = fuzz::ScratchPath(".partial");
    ::mkdir(f.c_str(), 0700);
    return f;
  }();
  static const series::FrameSpec frame = [] {
    series::FrameSpec f;
    f.id = "f001";
    f.detections_path = fuzz::ScratchPath(".f001.csv");
    fuzz::WriteInput(f.detections_path, reinterpret_cast<const uint8_t*>(fuzz::kResumeFrameInput),
                     sizeof fuzz::kResumeFrameInput - 1);
    return f;
  }();
  const nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, false);
  // LoadCachedFrame checksums the frame's input file at every call (a 1 MiB buffer, slow under
  // ASan): it is called only for a file of this cache's key, the only kind it reads further.
  if (j.is_object() && j.contains("key") && j["key"] == fuzz::kResumeKey) {
    if (!fuzz::WriteInput(folder + "/f001.cache.json", data, size)) return 0;
    const pipeline::ResumeCache cache{folder, fuzz::kResumeKey};
    const std::optional<calibrate::FrameReport> cached = pipeline::LoadCachedFrame(cache, frame);
    if (cached) {
      if (cached->frame_id != frame.id) std::abort();
      // A reused report is written again when the run stores its batch: it must read back.
      pipeline::FrameReportFromJson(pipeline::FrameReportToJson(*cached), "roundtrip.json");
    }
  }
  if (j.is_object() && j.contains("frames") && j["frames"].is_array())
    for (const nlohmann::json& e : j["frames"])
      if (e.is_object() && e.contains("report")) CheckReport(e["report"]);
  return 0;
}
