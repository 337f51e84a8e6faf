#include "run_tables.h"

#include <cmath>

#include "starcal/core/units.h"

namespace starcal::python {

py::dict FramesTable(const PyRun& r) {
  const auto& reports = r.run.reports;
  const py::ssize_t n = static_cast<py::ssize_t>(reports.size());
  py::list ids, series, status, reason, identified_by, parity, hint_note;
  py::array_t<double> focal(n), false_match(n), identification_ms(n);
  py::array_t<bool> used(n);
  py::array_t<int32_t> detected(n), stars_used(n);
  py::array_t<double> q({n, py::ssize_t{4}}), rms(n), sig({n, py::ssize_t{3}});
  for (py::ssize_t i = 0; i < n; ++i) {
    const calibrate::FrameReport& f = reports[i];
    ids.append(f.frame_id), series.append(f.series), status.append(calibrate::FrameStatusName(f.status)), reason.append(f.reason);
    detected.mutable_at(i) = f.stars_detected;
    identified_by.append(f.identified_by), hint_note.append(f.hint_note);
    parity.append(f.identification.ok ? ParityName(f.parity) : "");
    focal.mutable_at(i) = f.identification.ok ? f.identification.focal_length_mm : NAN;
    false_match.mutable_at(i) = f.false_match_probability, identification_ms.mutable_at(i) = f.identification_ms;
    const bool has = f.solution.has_value();
    used.mutable_at(i) = has && f.solution->used;
    stars_used.mutable_at(i) = has ? f.solution->stars_used : 0;
    const Eigen::Quaterniond qq = has ? f.solution->cam_from_icrs : f.identification.cam_from_icrs;
    q.mutable_at(i, 0) = qq.w(), q.mutable_at(i, 1) = qq.x(), q.mutable_at(i, 2) = qq.y(), q.mutable_at(i, 3) = qq.z();
    rms.mutable_at(i) = has ? f.solution->residual_rms_um / r.pixel_pitch_um : NAN;
    for (int k = 0; k < 3; ++k) sig.mutable_at(i, k) = has ? f.solution->attitude_sigma_rad[k] * kRadToArcsec : NAN;
  }
  py::dict d;
  d["frame_id"] = ids, d["series"] = series, d["status"] = status, d["reason"] = reason;
  d["stars_detected"] = detected, d["used"] = used, d["stars_used"] = stars_used;
  d["cam_from_icrs"] = q, d["residual_rms_px"] = rms, d["attitude_sigma_arcsec"] = sig;
  // The identification columns of frames.csv.
  d["identified_by"] = identified_by, d["identified_focal_length_mm"] = focal, d["parity"] = parity;
  d["false_match_probability"] = false_match, d["identification_ms"] = identification_ms, d["hint_note"] = hint_note;
  return d;
}

py::dict StarsTable(const PyRun& r) {
  const auto& stars = r.run.calibration.stars;
  const py::ssize_t n = static_cast<py::ssize_t>(stars.size());
  py::list frame_id;
  py::array_t<int32_t> frame(n);
  py::array_t<uint32_t> hip(n);
  py::array_t<bool> used(n);
  py::array_t<double> x(n), y(n), px(n), py_(n), rx(n), ry(n), vmag(n);
  const double pitch = r.pixel_pitch_um;
  for (py::ssize_t i = 0; i < n; ++i) {
    const calibrate::StarSolution& s = stars[i];
    const calibrate::CalibrationFrame& f = r.run.frames[s.frame];
    const identify::StarObservation& o = f.stars[s.star];
    frame_id.append(f.frame_id);
    frame.mutable_at(i) = s.frame, hip.mutable_at(i) = o.catalog_id, used.mutable_at(i) = s.used;
    x.mutable_at(i) = o.measured_px.x(), y.mutable_at(i) = o.measured_px.y();
    px.mutable_at(i) = s.predicted_px.x(), py_.mutable_at(i) = s.predicted_px.y();
    rx.mutable_at(i) = s.residual_um.x() / pitch, ry.mutable_at(i) = s.residual_um.y() / pitch;
    vmag.mutable_at(i) = o.v_mag;
  }
  py::dict d;
  d["frame"] = frame, d["frame_id"] = frame_id, d["catalog_id"] = hip, d["used"] = used;
  d["x_px"] = x, d["y_px"] = y, d["predicted_x_px"] = px, d["predicted_y_px"] = py_;
  d["residual_x_px"] = rx, d["residual_y_px"] = ry, d["v_mag"] = vmag;
  return d;
}

}  // namespace starcal::python
