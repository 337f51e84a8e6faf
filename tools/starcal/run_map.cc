// starcal map: apply a calibration to pixels (-> unit vectors) or directions (-> pixels).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>

#include "commands.h"
#include "starcal/calibration/calibration.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/csv.h"
#include "starcal/core/error.h"

namespace starcal::cli {

Command AddMap(CLI::App& app) {
  auto* sub = app.add_subcommand("map", "Pixels -> camera-frame unit vectors, or back, with a calibration");
  struct Args {
    std::string calibration, pixels, directions, out;
    double temperature_c = NAN;
    bool temperature_given = false;
    std::string spectral_class;
    bool pixel_phase = false;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("--calibration", a->calibration, "calibration.json")->required()->check(CLI::ExistingFile);
  auto* px = sub->add_option("--pixels", a->pixels, "CSV with x_px,y_px")->check(CLI::ExistingFile);
  auto* dir = sub->add_option("--directions", a->directions, "CSV with X,Y,Z (camera frame)")->check(CLI::ExistingFile);
  px->excludes(dir);
  dir->excludes(px);
  sub->add_option_function<double>(
      "--temperature-c",
      [a](double t) {
        a->temperature_c = t;
        a->temperature_given = true;
      },
      "Temperature (C) of the calibration's temperature-model sensor: f, x0, y0 from its law (clamped to its "
      "valid range, with a warning; an error when the calibration has no temperature model)");
  sub->add_option("--spectral-class", a->spectral_class,
                  "Spectral class (B, A, F, G, K, M) of the stars: applies the calibration's colour_model "
                  "(an error when it has none or not that class)")
      ->check(CLI::IsMember({"O", "B", "A", "F", "G", "K", "M"}));
  sub->add_flag("--pixel-phase", a->pixel_phase,
                "The pixels are centroids measured like the calibration's own (same detector and centroider): "
                "correct them by its pixel_phase block; with --directions, give the centroids such a chain measures");
  sub->add_option("--out", a->out, "Output CSV (default: standard output)");
  Runner run = [a]() {
    if (a->pixels.empty() && a->directions.empty()) throw OptionsError("map: give --pixels or --directions");
    const Calibration calibration = Calibration::Load(a->calibration);
    Conditions conditions;
    if (!std::isnan(a->temperature_c) || a->temperature_given) conditions.temperature_c = a->temperature_c;
    if (!a->spectral_class.empty()) conditions.spectral_class = a->spectral_class[0];
    conditions.pixel_phase = a->pixel_phase;
    calibration.CameraFor(conditions);  // refuses conditions the calibration has no model for, before any row
    if (calibration.TemperatureClamped(conditions)) {
      const TemperatureLaw& law = calibration.temperature_law();
      std::fprintf(stderr,
                   "warning: %g C lies outside the temperature model's valid range [%g, %g] C (%s); the model is "
                   "evaluated at %g C, as the C header does\n",
                   a->temperature_c, law.min_c, law.max_c, law.sensor.c_str(), law.ClampC(a->temperature_c));
    }
    // One row: the mapped values, or InputError naming the file and line.
    const auto row_error = [](const CsvTable& t, const std::string& path, size_t r, const Error& e) {
      return InputError(path + ":" + std::to_string(t.LineOf(r)), e.what());
    };
    std::string text;
    if (!a->pixels.empty()) {
      const CsvTable t = CsvTable::Read(a->pixels);
      const size_t cx = t.Column("x_px"), cy = t.Column("y_px");
      CsvWriter w({"x_px", "y_px", "X", "Y", "Z"});
      for (size_t r = 0; r < t.num_rows(); ++r) {
        const Eigen::Vector2d p(t.Number(r, cx), t.Number(r, cy));
        Eigen::Vector3d d;
        try {
          d = calibration.DirectionFromPixel(p, conditions);
        } catch (const DomainError& e) {
          throw row_error(t, a->pixels, r, e);
        }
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
        Eigen::Vector2d p;
        try {
          p = calibration.PixelFromDirection(d, conditions);
        } catch (const DomainError& e) {
          throw row_error(t, a->directions, r, e);
        }
        w.Add(d.x()).Add(d.y()).Add(d.z()).Add(p.x()).Add(p.y());
        w.EndRow();
      }
      text = w.text();
    }
    if (a->out.empty()) std::cout << text;  // a failed write to stdout is an error in main.cc
    else WriteFileAtomic(a->out, text);
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
