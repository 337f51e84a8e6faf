// starcal export: a calibration in formats other tools load (OpenCV YAML, FITS TAN-SIP header,
// C header for on-board software, camera-model JSON).
#include <cmath>
#include <cstdio>
#include <fmt/format.h>

#include "commands.h"
#include "starcal/calibration/calibration.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"
#include "starcal/export/c_header_export.h"
#include "starcal/export/fits_sip_export.h"
#include "starcal/export/frame_attitude.h"
#include "starcal/export/opencv_export.h"
#include "starcal/export/temperature_table.h"

namespace starcal::cli {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

Command AddExport(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "export", "Write a calibration as OpenCV YAML, a FITS TAN-SIP header, a C header or JSON");
  struct Args {
    std::string calibration, format, out, frames_csv, frame_id;
    std::string opencv_model = "auto", prefix = "starcal_cam";
    int temperature_samples = 11;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("--calibration", a->calibration, "calibration.json")->required()->check(CLI::ExistingFile);
  sub->add_option("--format", a->format,
                  "opencv (YAML, coefficients fitted to the model, fit error stated), fits-sip "
                  "(WCS header of one frame: needs --frames-csv), c-header (C99, on-board), "
                  "json (camera model only)")
      ->required()
      ->check(CLI::IsMember({"opencv", "fits-sip", "c-header", "json"}));
  sub->add_option("--out", a->out,
                  "Output file (fits-sip: a FITS file when it ends in .fits/.fit/.fts, else one "
                  "80-character card per line)")
      ->required();
  sub->add_option("--frames-csv", a->frames_csv, "fits-sip: frames.csv with the frame attitudes (qw, qx, qy, qz)")
      ->check(CLI::ExistingFile);
  sub->add_option("--frame-id", a->frame_id, "fits-sip: frame_id of the frame (optional with a one-frame CSV)");
  sub->add_option("--opencv-model", a->opencv_model,
                  "opencv: standard (k1 k2 p1 p2 k3), rational (+ k4 k5 k6), thin-prism (k1 k2 "
                  "p1 p2 k3 0 0 0 s1 s2 s3 s4), auto (standard, or the richer model that halves "
                  "the maximum error)")
      ->check(CLI::IsMember({"auto", "standard", "rational", "thin-prism"}))
      ->capture_default_str();
  sub->add_option("--prefix", a->prefix, "c-header: prefix of the C identifiers")->capture_default_str();
  sub->add_option("--temperature-samples", a->temperature_samples,
                  "c-header: rows of the temperature table for a polynomial temperature model")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  Runner run = [a]() {
    if (a->format != "fits-sip" && (!a->frames_csv.empty() || !a->frame_id.empty()))
      throw OptionsError("export: --frames-csv and --frame-id are for --format fits-sip");
    const nlohmann::json cj = ReadJsonFile(a->calibration);
    const Calibration calibration = Calibration::FromJson(cj, a->calibration);
    const camera::CameraModel& cam = calibration.camera();
    // What the format cannot carry is said, never dropped silently.
    if (calibration.ground_models().pixel_phase.estimated)
      std::fprintf(stderr,
                   "warning: %s has a pixel_phase block (the centroid bias of its own detector chain); the %s export "
                   "does not carry it: correct such centroids first (starcal map --pixel-phase)\n",
                   a->calibration.c_str(), a->format.c_str());
    if (calibration.colour_term().in_model)
      std::fprintf(stderr, "warning: %s has a colour term (classes %s); the %s export holds the mean-colour model only\n",
                   a->calibration.c_str(), calibration.colour_term().ClassNames().c_str(), a->format.c_str());
    if (calibration.temperature_law().in_model && a->format != "c-header")
      std::fprintf(stderr,
                   "warning: %s has a temperature model (%s); the %s export holds its top-level camera only "
                   "(--format c-header carries the law)\n",
                   a->calibration.c_str(), calibration.temperature_law().sensor.c_str(), a->format.c_str());
    std::string text, summary;
    if (a->format == "json") {
      text = camera::ToJson(cam).dump(2) + "\n";
      summary = "camera model";
    } else if (a->format == "opencv") {
      exports::OpenCvFitOptions options;
      options.distortion = a->opencv_model == "standard"     ? exports::OpenCvDistortion::kStandard
                           : a->opencv_model == "rational"   ? exports::OpenCvDistortion::kRational
                           : a->opencv_model == "thin-prism" ? exports::OpenCvDistortion::kThinPrism
                                                             : exports::OpenCvDistortion::kAuto;
      const exports::OpenCvCamera opencv = exports::FitOpenCvCamera(cam, options);
      text = exports::OpenCvYaml(opencv, a->calibration);
      summary = fmt::format("OpenCV {} model, fit RMS {:.4f} px, max {:.4f} px (undistortion max {:.4f} px)",
                            opencv.thin_prism ? "thin-prism" : opencv.rational ? "rational" : "standard",
                            opencv.fit_error.projection_rms_px,
                            opencv.fit_error.projection_max_px, opencv.fit_error.undistortion_max_px);
    } else if (a->format == "fits-sip") {
      if (a->frames_csv.empty()) throw OptionsError("export: --format fits-sip needs --frames-csv");
      const exports::FrameAttitude frame = exports::ReadFrameAttitude(a->frames_csv, a->frame_id);
      const Eigen::Quaterniond& cam_from_icrs = frame.cam_from_icrs;
      const std::string &time_utc = frame.time_utc, &frame_id = frame.frame_id;
      const exports::SipWcs wcs = exports::ComputeSipWcs(cam, cam_from_icrs, exports::FitsSipOptions());
      std::map<std::string, std::string> keywords{{"FRAMEID", frame_id}};
      if (!time_utc.empty()) keywords["DATE-OBS"] = time_utc.substr(0, time_utc.find_first_of("Zz"));
      const bool fits_file = EndsWith(a->out, ".fits") || EndsWith(a->out, ".fit") || EndsWith(a->out, ".fts");
      text = exports::FitsSipHeader(wcs, keywords, !fits_file);
      // Forward error of the written polynomials against the model, over the sensor.
      double max_px = 0.0;
      const double px_per_rad = cam.focal_length_mm / cam.sensor.pixel_pitch_mm();
      for (const auto& px : camera::PixelGridPx(cam.sensor, 129, 97)) {
        const Eigen::Vector3d model_icrs = cam_from_icrs.conjugate() * cam.DirectionFromPixel(px);
        const Eigen::Vector3d sip_icrs = exports::SipDirectionIcrs(wcs, px);
        max_px = std::max(max_px, std::atan2(model_icrs.cross(sip_icrs).norm(), model_icrs.dot(sip_icrs)) * px_per_rad);
      }
      summary = fmt::format("TAN-SIP order {} for frame {}: forward max {:.2e} px, inverse (AP/BP) max {:.2e} px",
                            wcs.a.degree(), frame_id, max_px, wcs.inverse_max_px);
    } else {
      const exports::TemperatureTable table =
          exports::TemperatureTableFromJson(cj, cam, a->calibration, a->temperature_samples);
      exports::CHeaderOptions options;
      options.prefix = a->prefix;
      options.source_note = a->calibration;
      text = exports::CHeader(cam, &table, options);
      summary = table.empty() ? std::string("C header")
                              : fmt::format("C header with {} temperature rows ({})", table.temperatures_c.size(), table.sensor);
    }
    WriteFileAtomic(a->out, text);
    std::fprintf(stderr, "export: %s -> %s\n", summary.c_str(), a->out.c_str());
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
