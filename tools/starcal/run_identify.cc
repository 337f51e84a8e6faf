// starcal identify: match every frame's detections with the catalogue.
#include <cstdio>

#include "commands.h"
#include "common.h"
#include "identify_args.h"
#include "starcal/core/atomic_file.h"
#include "starcal/pipeline/identify_frames.h"

namespace starcal::cli {

void AddIdentifyArgs(CLI::App* sub, IdentifyArgs* a) {
  sub->add_option("--threads", a->threads, "Worker threads")->check(CLI::Range(1, 256))->capture_default_str();
  sub->add_flag("--no-refraction", a->no_refraction, "Do not model atmospheric refraction (ground)");
  sub->add_flag("--no-aberration", a->no_aberration, "Do not model aberration");
  sub->add_flag("--no-space-motion", a->no_space_motion, "Do not apply proper motion and parallax");
  sub->add_flag("--chromatic-refraction", a->chromatic, "Refraction per star colour (B-V)");
  sub->add_option("--match-tolerance-px", a->tolerance_px, "Final match distance (px)")->check(CLI::Range(0.1, 100.0))->capture_default_str();
  sub->add_flag("--quiet", a->quiet, "No progress output");
  AddDetectionArgs(sub, &a->detection);
}

pipeline::IdentifyOptions MakeIdentifyOptions(const IdentifyArgs& a) {
  pipeline::IdentifyOptions o;
  o.num_threads = a.threads;
  o.physics.refraction = !a.no_refraction;
  o.physics.aberration = !a.no_aberration;
  o.physics.space_motion = !a.no_space_motion;
  o.physics.chromatic_refraction = a.chromatic;
  o.guided.final_tolerance_px = a.tolerance_px;
  o.detection = a.detection.options;
  o.detection_options_given = GivenDetectionArgs(a.detection);
  o.hot_pixel_map = !a.detection.no_hot_pixel_map;
  o.fixed_pattern = FixedPatternOptionsOf(a.detection);
  return o;
}

nlohmann::json IdentifyArgsJson(const IdentifyArgs& a) {
  return {{"threads", a.threads}, {"refraction", !a.no_refraction}, {"aberration", !a.no_aberration},
          {"space_motion", !a.no_space_motion}, {"chromatic_refraction", a.chromatic},
          {"match_tolerance_px", a.tolerance_px}, {"detection", DetectionArgsJson(a.detection)}};
}

Command AddIdentify(CLI::App& app) {
  auto* sub = app.add_subcommand("identify", "Identify the stars of every frame; writes frames.csv and stars.csv");
  struct Args {
    std::string manifest, out;
    IdentifyArgs id;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("manifest", a->manifest, "Series manifest (JSON)")->required();
  sub->add_option("--out", a->out, "Output folder")->required();
  AddIdentifyArgs(sub, &a->id);
  Runner run = [a]() {
    const series::Manifest m = ReadManifestForCommand(a->manifest);
    const pipeline::IdentifyOptions options = MakeIdentifyOptions(a->id);
    pipeline::CheckDetectionOptionsApply(m, options);  // before the work
    const catalog::Catalog cat = LoadCatalogFor(m, a->id.quiet);
    ProgressPrinter progress("identify", a->id.quiet);
    pipeline::IdentifyOutcome outcome;
    const auto reports = pipeline::IdentifyFrames(m, cat, options, std::ref(progress), &outcome);
    for (const auto& w : outcome.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (!a->id.quiet)
      for (const auto& r : reports) std::printf("%s\n", FrameIdentificationLine(r).c_str());
    RequireIdentifiedFrame(reports, m.path);
    MakeDirectories(a->out);
    WriteFrameTables(a->out, reports, nullptr, {});
    if (pipeline::WriteHotPixelsCsv(a->out, &outcome.masks))
      std::printf("%s\n", pipeline::SeriesMasksLine(outcome.masks).c_str());
    nlohmann::json summary = {{"summary", IdentificationSummary(reports)},
                              {"provenance", Provenance(CommandLine(), IdentifyArgsJson(a->id), &m)}};
    WriteFileAtomic(a->out + "/identify.json", summary.dump(2) + "\n");
    std::printf("%s\n", IdentificationSummary(reports).c_str());
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
