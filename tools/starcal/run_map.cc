// starcal map: apply a calibration to pixels (-> unit vectors) or directions (-> pixels).
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "starcal/analysis/colour_model.h"
#include "starcal/analysis/temperature.h"
#include "starcal/calibrate/ground_models.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/csv.h"
#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"

namespace starcal::cli {

Command AddMap(CLI::App& app) {
  auto* sub = app.add_subcommand("map", "Pixels -> camera-frame unit vectors, or back, with a calibration");
  struct Args {
    std::string calibration, pixels, directions, out;
    double temperature_c = NAN;
    std::string spectral_class;
    bool pixel_phase = false;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("--calibration", a->calibration, "calibration.json")->required()->check(CLI::ExistingFile);
  auto* px = sub->add_option("--pixels", a->pixels, "CSV with x_px,y_px")->check(CLI::ExistingFile);
  auto* dir = sub->add_option("--directions", a->directions, "CSV with X,Y,Z (camera frame)")->check(CLI::ExistingFile);
  px->excludes(dir);
  dir->excludes(px);
  sub->add_option("--temperature-c", a->temperature_c,
                  "Temperature (C) for a temperature-dependent calibration");
  sub->add_option("--spectral-class", a->spectral_class,
                  "Spectral class (B, A, F, G, K, M) of the stars: applies the calibration's colour_model "
                  "(unchanged when its type is none)")
      ->check(CLI::IsMember({"O", "B", "A", "F", "G", "K", "M"}));
  sub->add_flag("--pixel-phase", a->pixel_phase,
                "The pixels are centroids measured like the calibration's own (same detector and centroider): "
                "correct them by its pixel_phase block; with --directions, give the centroids such a chain measures");
  sub->add_option("--out", a->out, "Output CSV (default: standard output)");
  Runner run = [a]() {
    if (a->pixels.empty() && a->directions.empty()) throw OptionsError("map: give --pixels or --directions");
    const nlohmann::json cj = ReadJsonFile(a->calibration);
    camera::CameraModel cam = camera::CameraModelFromJson(cj, a->calibration);
    if (!std::isnan(a->temperature_c))  // f, x0, y0 from the temperature model (analysis/temperature.h)
      cam = analysis::CameraAtTemperature(cam, cj.value("temperature_model", nlohmann::json::object()),
                                          a->temperature_c, a->calibration);
    if (!a->spectral_class.empty()) {  // per-class distortion correction (analysis/colour_model.h)
      if (!cj.contains("colour_model"))
        throw InputError(a->calibration, "no colour_model block (written by starcal analyse) for --spectral-class");
      cam = analysis::CameraForClass(cam, cj.at("colour_model"), a->spectral_class[0], a->calibration);
    }
    calibrate::PixelPhaseCorrection phase;  // not estimated: pixels unchanged
    if (a->pixel_phase) {
      phase = calibrate::GroundModelsFromJson(cj, a->calibration).pixel_phase;
      if (!phase.estimated)
        throw InputError(a->calibration, "no pixel_phase block (calibrate --pixel-phase K writes one) for --pixel-phase");
    }
    std::string text;
    if (!a->pixels.empty()) {
      const CsvTable t = CsvTable::Read(a->pixels);
      const size_t cx = t.Column("x_px"), cy = t.Column("y_px");
      CsvWriter w({"x_px", "y_px", "X", "Y", "Z"});
      for (size_t r = 0; r < t.num_rows(); ++r) {
        const Eigen::Vector2d p(t.Number(r, cx), t.Number(r, cy));
        const Eigen::Vector3d d = cam.DirectionFromPixel(phase.CorrectPx(p));
        w.Add(p.x()).Add(p.y()).Add(d.x()).Add(d.y()).Add(d.z());
        w.EndRow();
      }
      text = w.text();
    } else {
      const CsvTable t = CsvTable::Read(a->directions);
      const size_t cx = t.Column("X"), cy = t.Column("Y"), cz = t.Column("Z");
      CsvWriter w({"X", "Y", "Z", "x_px", "y_px"});
      for (size_t r = 0; r < t.num_rows(); ++r) {
        const Eigen::Vector3d d(t.Number(r, cx), t.Number(r, cy), t.Number(r, cz));
        const auto p = cam.PixelFromDirection(d);
        w.Add(d.x()).Add(d.y()).Add(d.z());
        if (p) {
          const Eigen::Vector2d measured = phase.MeasuredPx(*p);
          w.Add(measured.x()).Add(measured.y());
        } else {
          w.Add(std::string("nan")).Add(std::string("nan"));
        }
        w.EndRow();
      }
      text = w.text();
    }
    if (a->out.empty()) std::cout << text;
    else WriteFileAtomic(a->out, text);
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
