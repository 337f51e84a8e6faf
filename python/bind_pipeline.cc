// starcal.Catalog, starcal.identify, starcal.calibrate and starcal.run: the pipeline of the
// library (pipeline::IdentifyFrames, pipeline::Run) on manifests whose frames may hold numpy
// detections or images.
#include <cmath>
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "bind_common.h"
#include "pipeline_args.h"
#include "run_tables.h"
#include "starcal/calibration/calibration.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/pipeline/run.h"
#include "starcal/report/report.h"

namespace starcal::python {

namespace {

// Pixels of a numpy array viewed by an Image, with the array kept alive as long as the image.
struct ArrayImage {
  py::array pixels;
  image::Image image;
  ~ArrayImage() {
    py::gil_scoped_acquire gil;  // the last reference may drop on any thread
    pixels = py::array();
  }
};

bool IsPath(const py::handle& object) {
  return py::isinstance<py::str>(object) || py::hasattr(object, "__fspath__");
}

}  // namespace

// A manifest from a path, or from a dict of the manifest's JSON whose frames may give
// 'detections' as a dict of arrays (starcal.detect's) and 'image' as a 2-D numpy array.
series::Manifest ManifestFromPython(const py::handle& manifest) {
  if (IsPath(manifest)) {
    const std::string path = PathOf(manifest);
    py::gil_scoped_release release;
    return series::ReadManifest(path);
  }
  if (!py::isinstance<py::dict>(manifest))
    throw OptionsError("manifest: expected a path or a dict (the manifest's JSON, SPEC section 4)");
  py::dict copy = py::module_::import("copy").attr("copy")(manifest);
  std::vector<py::object> detections, images;
  if (copy.contains("frames")) {
    py::list frames;
    for (const py::handle& frame : copy["frames"]) {
      if (!py::isinstance<py::dict>(frame)) throw InputError("manifest", "frames: every frame must be a dict");
      py::dict f = py::module_::import("copy").attr("copy")(frame);
      py::object dets = py::none(), img = py::none();
      if (f.contains("detections") && py::isinstance<py::dict>(f["detections"])) dets = f.attr("pop")("detections");
      if (f.contains("image") && py::isinstance<py::array>(f["image"])) img = f.attr("pop")("image");
      detections.push_back(dets);
      images.push_back(img);
      frames.append(f);
    }
    copy["frames"] = frames;
  }
  const std::string folder = std::filesystem::current_path().string();
  series::Manifest m = series::ParseManifest(JsonFromPython(copy, "manifest").dump(), "manifest", folder,
                                               series::ManifestOptions{false, series::FrameData::kInMemory});
  for (size_t i = 0; i < m.frames.size(); ++i) {
    series::FrameSpec& f = m.frames[i];
    const std::string name = "frame " + f.id;
    if (!detections[i].is_none())
      f.detections = std::make_shared<const std::vector<detect::Detection>>(
          DetectionsFromPython(detections[i], (name + " detections").c_str()));
    if (!images[i].is_none()) {
      auto holder = std::make_shared<ArrayImage>();
      holder->pixels = images[i].cast<py::array>();
      holder->image = ImageFromArray(holder->pixels, py::none(), (name + " image").c_str());
      f.image = std::shared_ptr<const image::Image>(holder, &holder->image);
    }
    series::StarsSourceOf(f);  // exactly one source per frame
  }
  return m;
}

// The catalogue: `catalog` when given, else the manifest's catalogue block.
std::shared_ptr<const catalog::Catalog> CatalogFor(const series::Manifest& m, const py::handle& catalog) {
  if (!catalog.is_none()) {
    if (!py::isinstance<catalog::Catalog>(catalog)) throw OptionsError("catalog: expected a starcal.Catalog");
    return catalog.cast<std::shared_ptr<catalog::Catalog>>();
  }
  py::gil_scoped_release release;
  return std::make_shared<const catalog::Catalog>(catalog::Catalog::Load(pipeline::CatalogOptionsFor(m)));
}

// The identification options of keyword arguments named like the CLI's (threads, refraction,
// aberration, space_motion, chromatic_refraction, match_tolerance_px, pattern_database); the
// keys used are removed from `kwargs`.
pipeline::IdentifyOptions IdentifyOptionsFrom(py::dict& kwargs) {
  pipeline::IdentifyOptions o;
  auto take = [&](const char* key) -> py::object {
    if (!kwargs.contains(key)) return py::none();
    return kwargs.attr("pop")(key);
  };
  if (auto v = take("threads"); !v.is_none()) o.num_threads = v.cast<int>();
  if (auto v = take("refraction_apparent"); !v.is_none()) o.physics.refraction = v.cast<bool>();
  if (auto v = take("aberration"); !v.is_none()) o.physics.aberration = v.cast<bool>();
  if (auto v = take("space_motion"); !v.is_none()) o.physics.space_motion = v.cast<bool>();
  if (auto v = take("chromatic_refraction"); !v.is_none()) o.physics.chromatic_refraction = v.cast<bool>();
  if (auto v = take("match_tolerance_px"); !v.is_none()) o.guided.final_tolerance_px = v.cast<double>();
  if (auto v = take("pattern_database"); !v.is_none()) o.pattern_database_path = PathOf(v);
  std::string why;
  if (!o.IsValid(&why)) throw OptionsError("identify: " + why);
  return o;
}

void RefuseUnknown(const py::dict& kwargs, const char* function) {
  for (const auto& [key, value] : kwargs)
    throw OptionsError(std::string(function) + ": unknown option '" + py::str(key).cast<std::string>() + "'");
}

namespace {

py::array_t<double> QuaternionArray(const Eigen::Quaterniond& q) {
  py::array_t<double> a(4);
  a.mutable_at(0) = q.w(), a.mutable_at(1) = q.x(), a.mutable_at(2) = q.y(), a.mutable_at(3) = q.z();
  return a;
}

// One frame's identification as a dict.
py::dict IdentificationToPython(const calibrate::FrameReport& r) {
  const identify::IdentifiedFrame& id = r.identification;
  py::dict d;
  d["frame_id"] = r.frame_id;
  d["identified"] = r.status == calibrate::FrameStatus::kOk;
  d["status"] = calibrate::FrameStatusName(r.status);
  d["reason"] = r.reason;
  d["stars_detected"] = r.stars_detected;
  // The chance that the matches arose by accident (lost-in-space or verified hint); None when not identified.
  d["false_match_probability"] =
      std::isnan(r.false_match_probability) ? py::object(py::none()) : py::object(py::float_(r.false_match_probability));
  d["identified_by"] = r.identified_by;  // "hint", "lost_in_space" or ""
  d["hint_note"] = r.hint_note;          // why a given hint was not used ("" otherwise)
  d["parity"] = ParityName(r.parity);
  d["identification_ms"] = r.identification_ms;
  d["cam_from_icrs"] = QuaternionArray(id.cam_from_icrs);
  const Pointing p = PointingFromCamFromIcrs(id.cam_from_icrs);
  d["boresight_ra_deg"] = p.ra_rad * kRadToDeg;
  d["boresight_dec_deg"] = p.dec_rad * kRadToDeg;
  d["roll_deg"] = p.roll_rad * kRadToDeg;
  d["focal_length_mm"] = id.focal_length_mm;
  d["residual_rms_px"] = id.residual_rms_px;
  const py::ssize_t n = static_cast<py::ssize_t>(id.stars.size());
  py::array_t<int32_t> det(n);
  py::array_t<uint32_t> hip(n), cat(n);
  py::array_t<double> x(n), y(n), dirs({n, py::ssize_t{3}}), vmag(n), bv(n);
  py::list cls;
  for (py::ssize_t i = 0; i < n; ++i) {
    const identify::StarObservation& s = id.stars[i];
    det.mutable_at(i) = s.detection_index, hip.mutable_at(i) = s.catalog_id, cat.mutable_at(i) = s.catalog_index;
    x.mutable_at(i) = s.measured_px.x(), y.mutable_at(i) = s.measured_px.y();
    for (int k = 0; k < 3; ++k) dirs.mutable_at(i, k) = s.direction_icrs[k];
    vmag.mutable_at(i) = s.v_mag, bv.mutable_at(i) = s.b_v;
    cls.append(std::string(1, s.spectral_class));
  }
  py::dict matches;
  matches["detection_index"] = det, matches["catalog_id"] = hip, matches["catalog_index"] = cat;
  matches["x_px"] = x, matches["y_px"] = y, matches["direction_icrs"] = dirs;
  matches["v_mag"] = vmag, matches["b_v"] = bv, matches["spectral_class"] = cls;
  d["matches"] = matches;
  return d;
}

// A pointing hint: a dict {ra_deg, dec_deg[, roll_deg]} (no roll: searched) or a quaternion (w, x, y, z) cam_from_icrs.
Pointing HintFromPython(const py::handle& hint) {
  if (py::isinstance<py::dict>(hint)) {
    const py::dict d = hint.cast<py::dict>();
    for (const char* key : {"ra_deg", "dec_deg"})
      if (!d.contains(key)) throw OptionsError(std::string("hint: no '") + key + "'");
    Pointing p;
    p.ra_rad = d["ra_deg"].cast<double>() * kDegToRad;
    p.dec_rad = d["dec_deg"].cast<double>() * kDegToRad;
    p.roll_rad = d.contains("roll_deg") ? d["roll_deg"].cast<double>() * kDegToRad : 0.0;  // absent: searched
    if (!std::isfinite(p.ra_rad) || !std::isfinite(p.roll_rad) || !(std::abs(p.dec_rad) <= kPi / 2))
      throw OptionsError("hint: ra_deg, roll_deg must be finite and dec_deg in [-90, 90]");
    return p;
  }
  bool single = false;
  const py::array_t<double> q = PointsArray(hint, 4, "hint", &single);
  if (!single) throw OptionsError("hint: expected one quaternion (w, x, y, z) or a dict ra_deg, dec_deg, roll_deg");
  const Eigen::Quaterniond quat(q.at(0, 0), q.at(0, 1), q.at(0, 2), q.at(0, 3));
  if (!std::isfinite(quat.norm()) || quat.norm() < 1e-9) throw OptionsError("hint: not a rotation quaternion");
  return PointingFromCamFromIcrs(quat.normalized());
}

}  // namespace

pipeline::CalibrationOptions CalibrationOptionsFrom(const std::string& method, py::dict& kwargs) {
  pipeline::CalibrationOptions c;
  if (method == "joint") c.method = pipeline::CalibrationMethod::kJoint;
  else if (method == "stepwise") c.method = pipeline::CalibrationMethod::kStepwise;
  else throw OptionsError("calibrate: method '" + method + "' is not joint or stepwise");
  auto take = [&](const char* key) -> py::object {
    if (!kwargs.contains(key)) return py::none();
    return kwargs.attr("pop")(key);
  };
  const bool ground_given = kwargs.contains("refraction") || kwargs.contains("sigma_floor_px") || kwargs.contains("pixel_phase");
  if (auto v = take("distortion_degree"); !v.is_none()) {
    c.distortion_degree = v.cast<int>();
  } else if (c.method == pipeline::CalibrationMethod::kJoint) {  // as the CLI: the model chosen by the data
    c.select_degree = true;
    c.select_ground_models = !ground_given;
  }
  if (auto v = take("loss"); !v.is_none()) {
    const std::string loss = v.cast<std::string>();
    pipeline::RobustLoss parsed;
    if (!pipeline::RobustLossFromName(loss, &parsed))
      throw OptionsError("calibrate: loss '" + loss + "' is not huber, cauchy or none");
    c.loss = parsed;
  }
  if (auto v = take("outlier_sigma"); !v.is_none()) c.outlier_sigma = v.cast<double>();
  if (auto v = take("stepwise_iterations"); !v.is_none()) c.stepwise_iterations = v.cast<int>();
  if (auto v = take("refraction"); !v.is_none()) {
    const std::string r = v.cast<std::string>();
    if (r == "estimate") c.refraction = pipeline::RefractionMode::kEstimate;
    else if (r != "none") throw OptionsError("calibrate: refraction '" + r + "' is not none or estimate");
  }
  if (auto v = take("refraction_zenith_deg"); !v.is_none()) {
    const auto radec = v.cast<std::vector<double>>();
    if (radec.size() != 2 || !std::isfinite(radec[0]) || !(std::abs(radec[1]) <= 90))
      throw OptionsError("calibrate: refraction_zenith_deg must be (RA, Dec) with Dec in [-90, 90] deg");
    c.refraction_zenith_start_icrs = UnitVectorFromRaDec(radec[0] * kDegToRad, radec[1] * kDegToRad);
  }
  if (auto v = take("sigma_floor_px"); !v.is_none()) c.sigma_floor_px = v.cast<double>();
  if (auto v = take("pixel_phase"); !v.is_none()) c.pixel_phase_harmonics = v.cast<int>();
  return c;
}

namespace {

std::unique_ptr<PyRun> RunPipeline(const py::handle& manifest, const std::string& method, const py::handle& catalog,
                                   const std::string& analysis_dir, py::dict kwargs) {
  pipeline::RunOptions o;
  o.identify = IdentifyOptionsFrom(kwargs);
  o.calibration = CalibrationOptionsFrom(method, kwargs);
  if (kwargs.contains("holdout")) o.holdout = kwargs.attr("pop")("holdout").cast<bool>();
  o.analyses = !analysis_dir.empty() && (o.calibration.select_degree || o.calibration.distortion_degree >= 1);
  if (o.analyses) {
    o.analysis.series_fit.distortion_degree = o.calibration.distortion_degree;  // Run sets the chosen one
    o.analysis.series_fit.num_threads = 1;  // as the CLI: results independent of the thread count
    o.analysis_dir = analysis_dir;
  }
  RefuseUnknown(kwargs, "calibrate");
  std::string why;
  if (!o.IsValid(&why)) throw OptionsError(why);
  const series::Manifest m = ManifestFromPython(manifest);
  pipeline::MakeCalibrator(o.calibration, m, series::StartingFocalLengthMm(m.camera));  // refuses what the manifest rules out
  const std::shared_ptr<const catalog::Catalog> cat = CatalogFor(m, catalog);
  auto out = std::make_unique<PyRun>();
  out->pixel_pitch_um = m.camera.pixel_pitch_um;
  out->provenance = {{"starcal_version", STARCAL_VERSION},
                     {"command_line", {"python: starcal." + std::string(analysis_dir.empty() ? "calibrate" : "run")}},
                     {"options", {{"method", method}}}};
  {
    py::gil_scoped_release release;
    out->run = pipeline::Run(o, m, *cat);
  }
  return out;
}

const char* const kPipelineOptionsDoc =
    "Options (keywords, as the CLI's): distortion_degree (joint: chosen by the data; stepwise: 5), loss ('huber', 'cauchy', 'none'; joint), "
    "outlier_sigma (5), stepwise_iterations (stepwise), refraction ('none' or 'estimate': one zenith and "
    "refraction law fitted for ground frames without a site), refraction_zenith_deg ((RA, Dec) where its search "
    "starts), sigma_floor_px, pixel_phase (harmonics), holdout (leave-one-frame-out cross-validation); "
    "identification: threads, match_tolerance_px, pattern_database (file of `starcal catalog build`), "
    "refraction_apparent, aberration, space_motion, chromatic_refraction (apparent-place switches). "
    "manifest: the path of a manifest (SPEC section 4), or a dict of its JSON whose frames may give "
    "'detections' as a dict of arrays (starcal.detect's) and 'image' as a 2-D numpy array instead of files; "
    "relative paths are resolved against the working folder. catalog: a starcal.Catalog (default: the "
    "manifest's catalogue block, loaded). The GIL is released while the pipeline runs.";

}  // namespace

void BindPipeline(py::module_& m) {
  py::class_<catalog::Catalog, std::shared_ptr<catalog::Catalog>>(
      m, "Catalog", "A star catalogue (Stellarium, Hipparcos I/239 or I/311) loaded once, for identify/calibrate.")
      .def_static(
          "load",
          [](const py::object& path, double max_magnitude, const std::string& format) {
            catalog::CatalogOptions o;
            if (!path.is_none()) o.path = PathOf(path);
            o.max_magnitude = max_magnitude;
            o.format = format;
            py::gil_scoped_release release;
            return std::make_shared<catalog::Catalog>(catalog::Catalog::Load(o));
          },
          py::arg("path") = py::none(), py::arg("max_magnitude") = 9.0, py::arg("format") = "auto",
          "Loads a catalogue: path a file or folder (None: the Stellarium default), stars to V <= max_magnitude, "
          "format 'auto', 'stellarium', 'hip_main' or 'hip2'. Raises InputError for a missing or bad file.")
      .def("__len__", &catalog::Catalog::size, "Number of stars.")
      .def_property_readonly("description", &catalog::Catalog::description, "What was loaded, one line.");

  m.def(
      "identify",
      [](const py::object& detections, const py::object& camera, const py::object& hint, const py::object& time_utc,
         const py::object& site, const py::object& catalog, const py::kwargs& kw) -> py::object {
        py::dict kwargs(kw);
        pipeline::IdentifyOptions o = IdentifyOptionsFrom(kwargs);
        RefuseUnknown(kwargs, "identify");
        py::dict manifest;
        if (py::isinstance<Calibration>(camera)) {
          const Calibration& c = camera.cast<const Calibration&>();
          manifest["camera"] = py::dict(py::arg("width_px") = c.sensor().width_px,
                                        py::arg("height_px") = c.sensor().height_px,
                                        py::arg("pixel_pitch_um") = c.sensor().pixel_pitch_um,
                                        py::arg("focal_length_mm") = c.focal_length_mm(), py::arg("parity") = "normal");
          o.camera = c.camera();
        } else {
          manifest["camera"] = camera;
        }
        if (!site.is_none()) manifest["site"] = site;
        const bool many = py::isinstance<py::list>(detections) || py::isinstance<py::tuple>(detections);
        const py::list frames_in = many ? py::list(detections) : py::list(py::make_tuple(detections));
        py::list frames;
        for (size_t i = 0; i < frames_in.size(); ++i) {
          py::dict f;
          f["id"] = many ? "frame" + std::to_string(i) : std::string("frame");
          f["time_utc"] = time_utc;
          f["detections"] = frames_in[i];
          frames.append(f);
        }
        manifest["frames"] = frames;
        if (time_utc.is_none()) throw OptionsError("identify: time_utc (ISO 8601 UTC of mid-exposure) is required");
        series::Manifest m = ManifestFromPython(manifest);
        if (!hint.is_none()) {
          const Pointing p = HintFromPython(hint);
          const bool has_roll = !py::isinstance<py::dict>(hint) || hint.cast<py::dict>().contains("roll_deg");
          for (auto& f : m.frames) f.pointing_hint = p, f.pointing_hint_has_roll = has_roll;
        }
        const std::shared_ptr<const catalog::Catalog> cat = CatalogFor(m, catalog);
        std::vector<calibrate::FrameReport> reports;
        pipeline::IdentifyOutcome outcome;
        {
          py::gil_scoped_release release;
          reports = pipeline::IdentifyFrames(m, *cat, o, nullptr, &outcome);
        }
        for (const std::string& w : outcome.warnings)  // e.g. a damaged pattern cache rebuilt
          if (PyErr_WarnEx(PyExc_RuntimeWarning, w.c_str(), 1) != 0) throw py::error_already_set();
        if (!many) return IdentificationToPython(reports.front());
        py::list out;
        for (const auto& r : reports) out.append(IdentificationToPython(r));
        return std::move(out);
      },
      py::arg("detections"), py::arg("camera"), py::kw_only(), py::arg("hint") = py::none(),
      py::arg("time_utc") = py::none(), py::arg("site") = py::none(), py::arg("catalog") = py::none(),
      "Identifies the stars of one frame (detections: a dict of arrays as starcal.detect returns) or of several "
      "(a list of such dicts), as `starcal identify` does: lost-in-space (pattern database built in memory, or "
      "pattern_database=FILE) when hint is None, else guided from the hint (a quaternion (w, x, y, z) "
      "cam_from_icrs, or a dict ra_deg, dec_deg, roll_deg), then refined. camera: the manifest's camera block "
      "(dict width_px, height_px, pixel_pitch_um, focal_length_mm, parity) or a Calibration (its camera "
      "projects the catalogue). time_utc: ISO 8601 UTC (required); site: the manifest's site block (None: in "
      "space). Returns a dict (a list of dicts for a list): identified, status, reason, cam_from_icrs (w, x, y, "
      "z; v_cam = R v_icrs), boresight_ra_deg, boresight_dec_deg, roll_deg, focal_length_mm (fitted), "
      "false_match_probability (lost in space; None from a hint), "
      "residual_rms_px, stars_detected, matches (dict "
      "of arrays detection_index, catalog_id (HIP), catalog_index, x_px, y_px, direction_icrs (N, 3), v_mag, "
      "b_v, spectral_class). Options: threads, match_tolerance_px, pattern_database, refraction_apparent, "
      "aberration, space_motion, chromatic_refraction.");

  py::class_<PyRun>(m, "CalibrationRun",
                    "The outcome of starcal.calibrate / starcal.run: the calibration and its per-frame and "
                    "per-star tables.")
      .def_property_readonly(
          "calibration",
          [](const PyRun& r) { return Calibration::FromJson(r.run.CalibrationJson(r.provenance), "calibration"); },
          "The calibration as a Calibration (the calibration.json this run writes).")
      .def_property_readonly(
          "calibration_json", [](const PyRun& r) { return PythonFromJson(r.run.CalibrationJson(r.provenance)); },
          "calibration.json as a dict (SPEC section 5).")
      .def_property_readonly("frames", &FramesTable,
                             "Per-frame table (dict of arrays, one entry per manifest frame): frame_id, series, "
                             "status, reason, stars_detected, used, stars_used, cam_from_icrs (N, 4: w, x, y, z), "
                             "residual_rms_px, attitude_sigma_arcsec (N, 3: about camera X, Y, Z).")
      .def_property_readonly("stars", &StarsTable,
                             "Per-star table (dict of arrays, every identified star of the calibrated frames): "
                             "frame, frame_id, catalog_id, used, x_px, y_px (measured), predicted_x_px, "
                             "predicted_y_px, residual_x_px, residual_y_px (tangent plane, in px), v_mag.")
      .def_property_readonly(
          "fit",
          [](const PyRun& r) {
            const calibrate::FitStatistics& f = r.run.calibration.fit;
            py::dict d;
            d["method"] = r.run.calibration.method;
            d["observations"] = f.observations, d["rejected"] = f.rejected, d["parameters"] = f.parameters;
            d["residual_rms_px"] = f.residual_rms_um / r.pixel_pitch_um;
            d["residual_rms_uncorrected_px"] = f.residual_rms_uncorrected_um / r.pixel_pitch_um;
            d["expected_rms_px"] = f.expected_rms_um / r.pixel_pitch_um;
            d["unit_weight_sigma"] = f.unit_weight_sigma, d["iterations"] = f.iterations, d["seconds"] = f.seconds;
            return d;
          },
          "Fit statistics (dict): method, observations, rejected, parameters, residual_rms_px, "
          "residual_rms_uncorrected_px, expected_rms_px, unit_weight_sigma, iterations, seconds.")
      .def_property_readonly(
          "holdout",
          [](const PyRun& r) -> py::object {
            if (!r.run.holdout) return py::none();
            const pipeline::HoldoutSummary& h = *r.run.holdout;
            py::dict d;
            d["folds"] = h.folds.size(), d["folds_ok"] = h.folds_ok, d["heldout_rms_px"] = h.heldout_rms_px;
            d["f_mean_mm"] = h.f_mean_mm, d["f_spread_px"] = h.f_spread_px;
            d["x0_spread_px"] = h.x0_spread_px, d["y0_spread_px"] = h.y0_spread_px;
            return std::move(d);
          },
          "Leave-one-frame-out summary (dict) with holdout=True, else None.")
      .def_property_readonly("warnings", [](const PyRun& r) { return r.run.warnings; },
                             "What was skipped or held, one line each.")
      .def_property_readonly("files", [](const PyRun& r) { return r.written; }, "Files starcal.run wrote.")
      .def(
          "write",
          [](PyRun& r, const py::object& out_dir) {
            const std::string dir = PathOf(out_dir);
            std::filesystem::create_directories(dir);
            r.written = pipeline::WriteRunOutputs(r.run, dir, r.provenance, r.pixel_pitch_um);
            return r.written;
          },
          py::arg("out_dir"),
          "Writes calibration.json, frames.csv, stars.csv (and the hold-out files) into out_dir, as `starcal "
          "calibrate --out` does; returns the names written.");

  m.def(
      "calibrate",
      [](const py::object& manifest, const std::string& method, const py::object& catalog, const py::kwargs& kw) {
        return RunPipeline(manifest, method, catalog, "", py::dict(kw));
      },
      py::arg("manifest"), py::arg("method") = "joint", py::kw_only(), py::arg("catalog") = py::none(),
      (std::string("Identifies and calibrates the frames of a manifest, as `starcal calibrate` (without writing "
                   "files; CalibrationRun.write does): method 'joint' (all frames at once) or 'stepwise' (the "
                   "paper's steps). Returns a CalibrationRun. Raises OptionsError for invalid options, "
                   "InputError for a bad manifest, SolveError when no frame can be calibrated. ") +
       kPipelineOptionsDoc).c_str());
  m.def(
      "run",
      [](const py::object& manifest, const py::object& out, const std::string& method, const py::object& catalog,
         bool report, const py::kwargs& kw) {
        const std::string dir = PathOf(out);
        std::filesystem::create_directories(dir);
        std::unique_ptr<PyRun> r = RunPipeline(manifest, method, catalog, dir, py::dict(kw));
        r->written = pipeline::WriteRunOutputs(r->run, dir, r->provenance, r->pixel_pitch_um);
        if (report) {  // as `starcal run`: a report that cannot be built (no Plotly.js) is a warning
          std::string failure;
          {
            py::gil_scoped_release release;
            try {
              report::WriteReport(dir, report::ReportOptions{});
            } catch (const Error& e) {
              failure = e.what();
            }
          }
          if (failure.empty()) {
            r->written.push_back("report.html");
          } else if (PyErr_WarnEx(PyExc_UserWarning, ("no report.html: " + failure).c_str(), 1) < 0) {
            throw py::error_already_set();
          }
        }
        return r;
      },
      py::arg("manifest"), py::arg("out"), py::arg("method") = "joint", py::kw_only(),
      py::arg("catalog") = py::none(), py::arg("report") = true,
      (std::string("The whole chain as `starcal run`: identify -> calibrate -> series analyses (distortion "
                   "degree >= 1) -> outputs in `out` (calibration.json, frames.csv, stars.csv, analysis/) -> "
                   "report.html (report=False: none; a warning when it cannot be built, e.g. Plotly.js missing). Returns a "
                   "CalibrationRun. ") + kPipelineOptionsDoc).c_str());
}

}  // namespace starcal::python
