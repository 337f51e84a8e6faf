#include "starcal/analysis/distortion_maps.h"

#include <Eigen/Dense>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/csv.h"
#include "starcal/core/error.h"

namespace starcal::analysis {

using camera::PolynomialDistortion;

namespace {

// Monomials of PolynomialDistortion's order, degree 0 (the constant alone) included.
void FieldBasis(int degree, double s, double t, double* values) {
  if (degree == 0) values[0] = 1.0;
  else PolynomialDistortion::BasisValues(degree, s, t, values);
}

}  // namespace

Eigen::RowVectorXd ResidualField::Basis(const Eigen::Vector2d& mm) const {
  const int nt = PolynomialDistortion::NumTerms(degree);
  Eigen::RowVectorXd b(nt);
  FieldBasis(degree, mm.x() / radius_mm, mm.y() / radius_mm, b.data());
  return b;
}

Eigen::Vector2d ResidualField::ValueUm(const Eigen::Vector2d& mm) const {
  if (!ok) return Eigen::Vector2d::Constant(NAN);
  const Eigen::RowVectorXd b = Basis(mm);
  return {b.dot(cu), b.dot(cv)};
}

ResidualField FitResidualField(const std::vector<Eigen::Vector2d>& mm, const std::vector<Eigen::Vector2d>& res,
                               int degree, double radius_mm) {
  ResidualField f;
  f.degree = degree;
  f.radius_mm = radius_mm;
  f.stars = static_cast<int>(mm.size());
  const int nt = PolynomialDistortion::NumTerms(degree);
  if (f.stars < 3 * nt || mm.size() != res.size()) return f;
  Eigen::MatrixXd a(f.stars, nt);
  Eigen::VectorXd bu(f.stars), bv(f.stars);
  for (int i = 0; i < f.stars; ++i) {
    bu[i] = res[i].x();
    bv[i] = res[i].y();
    Eigen::RowVectorXd row(nt);  // a is column-major: fill through a contiguous row
    FieldBasis(degree, mm[i].x() / radius_mm, mm[i].y() / radius_mm, row.data());
    a.row(i) = row;
  }
  const Eigen::MatrixXd n = a.transpose() * a;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(n);
  if (ldlt.info() != Eigen::Success) return f;
  f.cu = ldlt.solve(a.transpose() * bu);
  f.cv = ldlt.solve(a.transpose() * bv);
  const double ss = (a * f.cu - bu).squaredNorm() + (a * f.cv - bv).squaredNorm();
  const double var = ss / (2.0 * (f.stars - nt));
  f.rms_um = std::sqrt(ss / (2.0 * f.stars));
  f.covariance = ldlt.solve(Eigen::MatrixXd::Identity(nt, nt)) * var;
  f.normal = n;
  f.sum_squares_um2 = ss;
  f.ok = f.cu.allFinite() && f.cv.allFinite();
  return f;
}

bool SpectralClassOptions::IsValid(std::string* error) const {
  if (degree < 0 || degree > 5 || min_stars < 1 || classes.empty()) {
    if (error) *error = "class fit degree must be 0..5, min_stars >= 1, classes non-empty";
    return false;
  }
  if (!(colour_max_p_value > 0 && colour_max_p_value < 1)) {
    if (error) *error = "colour-term p-value threshold must be in (0, 1)";
    return false;
  }
  return true;
}

SpectralClassAnalysis AnalyseSpectralClasses(const std::vector<calibrate::CalibrationFrame>& frames,
                                             const calibrate::CalibrationResult& result,
                                             const SpectralClassOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("spectral classes: " + why);
  SpectralClassAnalysis sa;
  const auto& sensor = result.camera.sensor;
  const double radius = sensor.NormalisationRadiusMm();
  std::map<char, std::vector<Eigen::Vector2d>> pos, res;
  std::vector<Eigen::Vector2d> all_pos, all_res;
  for (const auto& st : result.stars) {
    if (!st.used || st.frame < 0 || st.frame >= static_cast<int>(frames.size())) continue;
    const auto& fr = frames[st.frame];
    if (st.star < 0 || st.star >= static_cast<int>(fr.stars.size()) || !st.residual_um.allFinite()) continue;
    const auto& o = fr.stars[st.star];
    const Eigen::Vector2d mm = sensor.SensorMmFromPixel(o.measured_px);
    all_pos.push_back(mm);
    all_res.push_back(st.residual_um);
    pos[o.spectral_class].push_back(mm);
    res[o.spectral_class].push_back(st.residual_um);
  }
  sa.mean = FitResidualField(all_pos, all_res, options.degree, radius);
  if (!sa.mean.ok) {
    sa.reason = fmt::format("{} used stars: too few for a degree-{} field", all_pos.size(), options.degree);
    return sa;
  }
  int ok_classes = 0;
  for (char c : options.classes) {
    ClassField cf;
    cf.spectral_class = c;
    cf.stars = static_cast<int>(pos[c].size());
    if (cf.stars < options.min_stars) {
      cf.reason = fmt::format("{} stars of class {} (at least {} needed)", cf.stars, c, options.min_stars);
    } else {
      cf.field = FitResidualField(pos[c], res[c], options.degree, radius);
      cf.ok = cf.field.ok;
      if (!cf.ok) cf.reason = fmt::format("{} stars of class {}: field fit failed", cf.stars, c);
    }
    ok_classes += cf.ok;
    sa.classes.push_back(cf);
  }
  if (ok_classes < 2) {
    sa.reason = fmt::format("{} class(es) with enough stars; at least 2 needed", ok_classes);
    return sa;
  }
  sa.ok = true;
  return sa;
}

EdgeDifference CornerRadialDifference(const ResidualField& a, const ResidualField& b,
                                      const camera::SensorGeometry& sensor, bool b_is_superset_of_a) {
  EdgeDifference e;
  if (!a.ok || !b.ok || a.degree != b.degree) return {NAN, NAN};
  const Eigen::Vector2d h = sensor.HalfExtentMm();
  const int nt = static_cast<int>(a.cu.size());
  Eigen::RowVectorXd gu = Eigen::RowVectorXd::Zero(nt), gv = Eigen::RowVectorXd::Zero(nt);
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const Eigen::Vector2d c(sx * h.x(), sy * h.y());
      const Eigen::Vector2d dir = c.normalized();
      const Eigen::RowVectorXd basis = a.Basis(c);
      gu += 0.25 * dir.x() * basis;
      gv += 0.25 * dir.y() * basis;
    }
  e.radial_um = gu.dot(a.cu - b.cu) + gv.dot(a.cv - b.cv);
  const double va = gu.dot(gu * a.covariance) + gv.dot(gv * a.covariance);
  const double vb = gu.dot(gu * b.covariance) + gv.dot(gv * b.covariance);
  e.sigma_um = std::sqrt(std::max(0.0, b_is_superset_of_a ? va - vb : va + vb));
  return e;
}

std::vector<SeriesDistortion> FitSeriesDistortions(const std::vector<calibrate::CalibrationFrame>& frames,
                                                   const camera::SensorGeometry& sensor, double focal_start_mm,
                                                   const calibrate::JointOptions& options,
                                                   const std::string& temperature_sensor) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<calibrate::CalibrationFrame>> by_series;
  for (const auto& f : frames) {
    if (!by_series.count(f.series)) order.push_back(f.series);
    by_series[f.series].push_back(f);
  }
  std::vector<SeriesDistortion> out;
  for (const auto& name : order) {
    SeriesDistortion sd;
    sd.series = name;
    double t = 0;
    int nt = 0;
    for (const auto& f : by_series[name]) {
      auto it = f.temperatures_c.find(temperature_sensor);
      if (it != f.temperatures_c.end()) t += it->second, ++nt;
    }
    sd.temperature_c = nt ? t / nt : NAN;
    try {
      const auto r = calibrate::CalibrateJoint(by_series[name], sensor, focal_start_mm, options);
      sd.camera = r.camera;
      sd.ok = true;
    } catch (const Error& e) {
      sd.reason = e.what();
    }
    out.push_back(sd);
  }
  return out;
}

Eigen::Vector2d DistortionUm(const camera::CameraModel& camera, const Eigen::Vector2d& px) {
  return camera.DistortionMm(camera.sensor.SensorMmFromPixel(px)) * 1e3;
}

Eigen::Vector2d DistortionFocalFixedUm(const camera::CameraModel& camera, double fixed_focal_mm,
                                       const Eigen::Vector2d& px) {
  const Eigen::Vector2d mm = camera.sensor.SensorMmFromPixel(px);
  const Eigen::Vector2d rel = mm - camera.principal_point_mm;
  const Eigen::Vector2d d = camera.DistortionMm(mm);
  return ((fixed_focal_mm / camera.focal_length_mm) * (rel + d) - rel) * 1e3;
}

std::vector<DesignPoint> ReadDesignGrid(const std::string& path, const camera::SensorGeometry* sensor) {
  const CsvTable t = CsvTable::Read(path);
  const size_t cx = t.Column("x_px"), cy = t.Column("y_px"), cdx = t.Column("dx_um"), cdy = t.Column("dy_um");
  if (t.num_rows() < 12) throw InputError(path, fmt::format("{} grid points; at least 12 needed", t.num_rows()));
  std::vector<DesignPoint> points;
  for (size_t r = 0; r < t.num_rows(); ++r) {
    DesignPoint p;
    p.calibrated_um = p.difference_um = Eigen::Vector2d::Zero();  // set by CompareWithDesign
    p.px = {t.Number(r, cx), t.Number(r, cy)};
    p.design_um = {t.Number(r, cdx), t.Number(r, cdy)};
    if (sensor && (p.px.x() < -0.5 || p.px.y() < -0.5 || p.px.x() > sensor->width_px - 0.5 ||
                   p.px.y() > sensor->height_px - 0.5))
      throw InputError(path, fmt::format("line {}: point ({}, {}) px is off the {} x {} sensor", t.LineOf(r),
                                         p.px.x(), p.px.y(), sensor->width_px, sensor->height_px));
    points.push_back(p);
  }
  return points;
}

DesignComparison CompareWithDesign(const camera::CameraModel& camera, const std::string& path) {
  const auto& s = camera.sensor;
  DesignComparison dc;
  dc.points = ReadDesignGrid(path, &s);
  for (DesignPoint& p : dc.points) p.calibrated_um = DistortionUm(camera, p.px);
  // Gauge fields g0..g5 in (s, t) = (u, v) / R, see camera/gauge.h.
  const double radius = s.NormalisationRadiusMm();
  const int n = static_cast<int>(dc.points.size());
  Eigen::MatrixXd a(2 * n, 6);
  Eigen::VectorXd b(2 * n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d st = s.SensorMmFromPixel(dc.points[i].px) / radius;
    const double x = st.x(), y = st.y();
    a.row(2 * i) << 1, 0, x, -y, x * x, x * y;
    a.row(2 * i + 1) << 0, 1, y, x, x * y, y * y;
    const Eigen::Vector2d d = dc.points[i].calibrated_um - dc.points[i].design_um;
    b[2 * i] = d.x();
    b[2 * i + 1] = d.y();
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < 6) throw InputError(path, "grid points do not span the sensor (gauge fields not separable)");
  dc.gauge_removed_um = qr.solve(b);
  const Eigen::VectorXd r = b - a * dc.gauge_removed_um;
  double ss = 0;
  for (int i = 0; i < n; ++i) {
    auto& p = dc.points[i];
    p.difference_um = {r[2 * i], r[2 * i + 1]};
    const double len = p.difference_um.norm();
    dc.mean_um += len / n;
    ss += len * len;
    dc.max_um = std::max(dc.max_um, len);
    dc.mean_difference_um += p.difference_um / n;
  }
  dc.rms_um = std::sqrt(ss / n);
  return dc;
}

}  // namespace starcal::analysis
