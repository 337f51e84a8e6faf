// starcal plan: predicted accuracy of a planned series (docs/planning.md). MANIFEST is a normal
// manifest whose frames carry only their planned pointing (pointing_hint with roll), time,
// temperatures and platform angle; writes plan.json and plan.html into --out.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "commands.h"
#include "common.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/plan/design.h"
#include "starcal/plan/plan.h"
#include "starcal/plan/plan_json.h"
#include "starcal/report/plan_report.h"

namespace starcal::cli {

Command AddPlan(CLI::App& app) {
  auto* sub = app.add_subcommand("plan", "Predict what a planned series will deliver: plan.json (predicted.* sigmas), "
                                         "plan.html");
  struct Args {
    std::string manifest, out, plotly_js;
    plan::PlanOptions options;
    bool no_html = false, quiet = false, design = false;
    plan::DesignOptions design_options;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("manifest", a->manifest, "Manifest of planned frames (pointing_hint, time_utc; no images)")
      ->required()->check(CLI::ExistingFile);
  sub->add_option("--out", a->out, "Output folder")->required();
  sub->add_option("--stars-per-frame", a->options.stars_per_frame, "Brightest catalogue stars used per frame")
      ->check(CLI::Range(6, 100000))->capture_default_str();
  sub->add_option("--centroid-sigma-um", a->options.centroid_sigma_um, "Centroid 1-sigma per axis (um)")
      ->check(CLI::Range(1e-6, 1000.0))->capture_default_str();
  sub->add_option("--distortion-degree", a->options.distortion_degree,
                  "Degree of the joint fit's gauge-fixed polynomial (0: pinhole)")
      ->check(CLI::Range(0, camera::PolynomialDistortion::kMaxDegree))->capture_default_str();
  sub->add_option("--target-kf", a->options.target_fill, "frames_needed: field fill K_f to reach")
      ->check(CLI::Range(1e-6, 1.0))->capture_default_str();
  sub->add_option("--min-points", a->options.min_points, "frames_needed: points to reach")
      ->check(CLI::Range(0, 100000000))->capture_default_str();
  sub->add_option("--fill-cells", a->options.grid.cols, "Cells across and down of the K_f grid")
      ->check(CLI::Range(1, 200))->capture_default_str()
      ->each([a](const std::string&) { a->options.grid.rows = a->options.grid.cols; });
  sub->add_option("--table-frames", a->options.table_frame_counts,
                  "Frame counts of the accuracy table (default 1 2 3 5 10 20 30 50 100 ... and all)");
  sub->add_option("--plotly-js", a->plotly_js, "plotly.min.js to inline in plan.html (as for starcal report)");
  sub->add_flag("--no-html", a->no_html, "Write plan.json only");
  sub->add_flag("--design", a->design,
                "Propose the series: MANIFEST gives camera, site and catalogue (no frames); compares rotation and "
                "static modes, writes design.json, planned_manifest.json and its plan");
  auto* start = sub->add_option("--start-utc", a->design_options.start_utc,
                                "--design: start of the observing window (ISO 8601 UTC)");
  auto* window = sub->add_option("--window-hours", a->design_options.window_hours,
                                 "--design: length of the observing window (h)")
                     ->check(CLI::Range(1e-3, 744.0))->capture_default_str();
  auto* interval = sub->add_option("--rotation-interval-s", a->design_options.rotation_interval_s,
                                   "--design: time between frames on the rotation platform (s)")
                       ->check(CLI::Range(1e-3, 86400.0))->capture_default_str();
  sub->add_flag("--quiet", a->quiet, "No summary");
  Runner run = [a, start, window, interval]() {
    const auto t0 = std::chrono::steady_clock::now();
    if (!a->design)
      for (const CLI::Option* o : {start, window, interval})
        if (o->count() > 0) throw OptionsError(o->get_name() + " applies only with --design");
    if (a->design) {
      a->design_options.plan = a->options;
      std::string why;
      if (!a->design_options.IsValid(&why)) throw OptionsError("plan --design: " + why);
    }
    const series::Manifest m = series::ReadManifest(
        a->manifest, series::ManifestOptions{false, a->design ? series::FrameData::kDesign : series::FrameData::kPlanned});
    const catalog::Catalog cat = LoadCatalogFor(m, a->quiet);
    std::optional<plan::Design> design;
    if (a->design) design = plan::MakeDesign(m, cat, a->design_options);
    const series::Manifest& planned = design ? design->manifest : m;
    const plan::Plan p = plan::MakePlan(planned, cat, a->options);
    nlohmann::json j = plan::PlanToJson(p, a->options);
    j["provenance"] = Provenance(CommandLine(), j["options"], &m);
    j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    nlohmann::json design_json;
    if (design) {
      design_json = plan::DesignToJson(*design, a->design_options);
      design_json["provenance"] = j["provenance"];
      design_json["seconds"] = j["seconds"];
    }
    // Everything is computed (and the page built) before anything is written.
    std::string html;
    if (!a->no_html) {
      nlohmann::json page = j;
      if (design) page["design"] = design_json;
      html = report::PlanReportHtml(page, a->plotly_js);
    }
    MakeDirectories(a->out);
    if (design) {
      const std::string folder = std::filesystem::absolute(a->out).lexically_normal().string();
      WriteFileAtomic(a->out + "/planned_manifest.json", series::ManifestToJson(design->manifest, folder).dump(1) + "\n");
      WriteFileAtomic(a->out + "/design.json", design_json.dump(2) + "\n");
    }
    WriteFileAtomic(a->out + "/plan.json", j.dump(2) + "\n");
    if (!a->no_html) WriteFileAtomic(a->out + "/plan.html", html);
    if (design && !a->quiet) {
      const plan::FieldCandidate& f = design->field;
      if (planned.site)
        std::printf("design: field az %.0f el %.0f deg (RA %.2f Dec %.2f at the start), %d stars to V %.1f\n",
                    f.azimuth_deg, f.elevation_deg, f.ra_deg, f.dec_deg, f.stars, m.catalog.max_magnitude);
      else
        std::printf("design: field RA %.2f Dec %.2f deg, %d stars to V %.1f\n", f.ra_deg, f.dec_deg, f.stars,
                    m.catalog.max_magnitude);
      std::printf("design: %s recommended: %s\n", plan::ShootingModeName(design->recommended_mode),
                  design->reason.c_str());
      std::printf("design: %zu frames -> %s/planned_manifest.json\n", design->manifest.frames.size(), a->out.c_str());
    }
    if (!a->quiet) {
      const auto& pr = p.predicted;
      std::printf("plan: %d frames, %d stars, K_f %.3f; x0/y0 sigma %.3f/%.3f um, f sigma %.3f um, mapping error "
                  "%.4f um RMS; attitude %.3f/%.3f/%.3f arcsec\n",
                  pr.frames, pr.stars, pr.field_fill, pr.principal_point_sigma_um.x(), pr.principal_point_sigma_um.y(),
                  pr.focal_length_sigma_um, pr.mapping_error_rms_um, pr.attitude_sigma_arcsec.x(),
                  pr.attitude_sigma_arcsec.y(), pr.attitude_sigma_arcsec.z());
      std::printf("frames needed for K_f %.2f and %d points: %s in order, %s selected (%.2f s)\n",
                  a->options.target_fill, a->options.min_points,
                  p.frames_needed.in_order < 0 ? "never" : std::to_string(p.frames_needed.in_order).c_str(),
                  p.frames_needed.selection.reached ? std::to_string(p.frames_needed.selection.frames.size()).c_str()
                                                    : "never",
                  j["seconds"].get<double>());
    }
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
