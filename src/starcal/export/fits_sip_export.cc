#include "starcal/export/fits_sip_export.h"

#include <Eigen/Dense>
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "starcal/core/error.h"
#include "starcal/core/rotation.h"

namespace starcal::exports {
namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

// Drops the terms of total degree below min_total_degree.
Polynomial2 WithoutLowTerms(const Polynomial2& p, int min_total_degree) {
  Polynomial2 q(p.degree());
  for (int i = 0; i <= p.degree(); ++i)
    for (int j = 0; i + j <= p.degree(); ++j)
      if (i + j >= min_total_degree) q.set_coefficient(i, j, p.coefficient(i, j));
  return q;
}

// One 80-character card "KEYWORD = value / comment" (value right-justified to column 30 when
// it is short, as the fixed format asks).
std::string Card(const std::string& key, const std::string& value, const std::string& comment) {
  std::string card = fmt::format("{:<8}= {:>20}", key, value);
  if (!comment.empty() && card.size() + 3 < 80) card += " / " + comment;
  card.resize(80, ' ');
  return card;
}
std::string StringValue(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += (c == '\'') ? std::string("''") : std::string(1, c);
  while (quoted.size() < 9) quoted += ' ';  // strings are at least 8 characters
  return fmt::format("{:<20}", quoted + "'");
}
std::string NumberValue(double v) { return fmt::format("{:.16E}", v); }
std::string Comment(const std::string& text) {
  std::string card = "COMMENT " + text;
  card.resize(80, ' ');
  return card;
}

}  // namespace

bool FitsStringValueFits(const std::string& text) {
  size_t quoted = 0;
  for (char c : text) {
    if (c < 0x20 || c > 0x7e) return false;
    quoted += c == '\'' ? 2 : 1;
  }
  return quoted <= 68;
}

bool FitsSipOptions::IsValid(std::string* error) const {
  std::string problem;
  if (inverse_order < 0 || inverse_order > 9) problem = "inverse_order must be 0 (auto) or 1..9";
  else if (inverse_grid_cols < 8 || inverse_grid_rows < 8) problem = "inverse grid must be at least 8 x 8";
  if (problem.empty()) return true;
  if (error != nullptr) *error = problem;
  return false;
}

SipWcs ComputeSipWcs(const camera::CameraModel& model, const Eigen::Quaterniond& cam_from_icrs,
                     const FitsSipOptions& options) {
  std::string problem;
  if (!options.IsValid(&problem)) throw OptionsError("FITS-SIP export options: " + problem);
  if (!model.IsValid(&problem)) throw OptionsError("FITS-SIP export: " + problem);
  if (!(std::abs(cam_from_icrs.norm() - 1.0) < 1e-6))
    throw OptionsError("FITS-SIP export: attitude quaternion is not a unit quaternion");
  const Eigen::Matrix3d r = cam_from_icrs.normalized().toRotationMatrix();
  const Eigen::Vector3d x_cam = r.row(0).transpose(), y_cam = r.row(1).transpose(),
                        boresight = r.row(2).transpose();
  const Eigen::Vector3d east_raw = Eigen::Vector3d::UnitZ().cross(boresight);
  if (east_raw.norm() < 1e-9) throw SolveError("FITS-SIP export: the boresight is at a celestial pole");
  const Eigen::Vector3d east = east_raw.normalized(), north = boresight.cross(east);
  Eigen::Matrix2d rotation;  // (xi, eta) = rotation * (X/Z, Y/Z)
  rotation << east.dot(x_cam), east.dot(y_cam), north.dot(x_cam), north.dot(y_cam);

  const auto ref_px = model.PixelFromDirection(Eigen::Vector3d::UnitZ());
  if (!ref_px) throw SolveError("FITS-SIP export: no pixel sees the camera's +Z axis");
  const double pitch_mm = model.sensor.pixel_pitch_mm();
  // M = diag(c, 1) takes pixel axes to sensor axes (c the column sign of the readout parity,
  // sensor_geometry.h): the tangent point in px is M (u' + delta + M D_px), so the linear part
  // is I + M J M and CD carries M (det CD < 0 relative to the normal readout when flipped).
  const double c = model.sensor.ColumnSign();
  const Eigen::Matrix2d mirror = Eigen::Vector2d(c, 1.0).asDiagonal();
  Eigen::Matrix2d jacobian;
  model.DistortionMm(model.sensor.SensorMmFromPixel(*ref_px), &jacobian);
  const Eigen::Matrix2d scale = Eigen::Matrix2d::Identity() + mirror * jacobian * mirror;
  const Eigen::Matrix2d scale_inv = scale.inverse();

  SipWcs wcs;
  wcs.naxis1 = model.sensor.width_px;
  wcs.naxis2 = model.sensor.height_px;
  wcs.crpix = *ref_px + Eigen::Vector2d::Ones();
  double ra = 0, dec = 0;
  RaDecFromVector(boresight, &ra, &dec);
  wcs.crval_deg = Eigen::Vector2d(ra, dec) * kDegPerRad;
  wcs.cd_deg = kDegPerRad * (pitch_mm / model.focal_length_mm) * rotation * mirror * scale;

  // Distortion in px as polynomials of the offset (u', v') from the reference pixel.
  Polynomial2 du_mm, dv_mm;
  DistortionPolynomialsMm(model, &du_mm, &dv_mm);
  const double radius_mm = model.sensor.NormalisationRadiusMm();
  const Eigen::Vector2d ref_offset_s = model.sensor.SensorMmFromPixel(*ref_px) / radius_mm;
  const double step = pitch_mm / radius_mm;
  const Polynomial2 du_px = du_mm.Affine(c * step, ref_offset_s.x(), step, ref_offset_s.y()) * (1.0 / pitch_mm);
  const Polynomial2 dv_px = dv_mm.Affine(c * step, ref_offset_s.x(), step, ref_offset_s.y()) * (1.0 / pitch_mm);
  // Tangent-plane point in px (pixel axes): u' + (p* - principal point) + M D_px(u').
  const Eigen::Vector2d delta = *ref_px - model.principal_point_px();
  const Polynomial2 u = Polynomial2::Variable(0), v = Polynomial2::Variable(1);
  const Polynomial2 tu = u + Polynomial2::Constant(delta.x()) + du_px * c;
  const Polynomial2 tv = v + Polynomial2::Constant(delta.y()) + dv_px;
  const int order = std::max(2, std::max(du_mm.degree(), dv_mm.degree()));
  // The constant and linear terms are zero by construction (to the 1e-9 px of p*); dropped.
  const Polynomial2 f = WithoutLowTerms(tu * scale_inv(0, 0) + tv * scale_inv(0, 1) - u, 2);
  const Polynomial2 g = WithoutLowTerms(tu * scale_inv(1, 0) + tv * scale_inv(1, 1) - v, 2);
  wcs.a = WithoutLowTerms(f + Polynomial2(order), 2);
  wcs.b = WithoutLowTerms(g + Polynomial2(order), 2);

  // Inverse: u' = U + AP(U, V) with U = u' + f(u'), least squares in scaled monomials.
  const int inverse_order = options.inverse_order > 0 ? options.inverse_order : std::min(9, order + 2);
  auto fit_inverse = [&](int cols, int rows, bool fit) {
    const std::vector<Eigen::Vector2d> grid = camera::PixelGridPx(model.sensor, cols, rows);
    std::vector<Eigen::Vector2d> forward(grid.size()), offset(grid.size());
    double extent = 1.0;
    for (size_t k = 0; k < grid.size(); ++k) {
      offset[k] = grid[k] - *ref_px;
      forward[k] = offset[k] + Eigen::Vector2d(wcs.a.Evaluate(offset[k].x(), offset[k].y()),
                                               wcs.b.Evaluate(offset[k].x(), offset[k].y()));
      extent = std::max(extent, forward[k].cwiseAbs().maxCoeff());
    }
    if (fit) {
      std::vector<std::pair<int, int>> terms;
      for (int n = 1; n <= inverse_order; ++n)
        for (int q = 0; q <= n; ++q) terms.push_back({n - q, q});
      Eigen::MatrixXd design(grid.size(), terms.size());
      Eigen::MatrixXd rhs(grid.size(), 2);
      for (size_t k = 0; k < grid.size(); ++k) {
        const Eigen::Vector2d w = forward[k] / extent;
        for (size_t t = 0; t < terms.size(); ++t)
          design(k, t) = std::pow(w.x(), terms[t].first) * std::pow(w.y(), terms[t].second);
        rhs.row(k) = (offset[k] - forward[k]).transpose();
      }
      const Eigen::MatrixXd solution = design.colPivHouseholderQr().solve(rhs);
      wcs.ap = Polynomial2(inverse_order);
      wcs.bp = Polynomial2(inverse_order);
      for (size_t t = 0; t < terms.size(); ++t) {
        const double unscale = std::pow(extent, -(terms[t].first + terms[t].second));
        wcs.ap.set_coefficient(terms[t].first, terms[t].second, solution(t, 0) * unscale);
        wcs.bp.set_coefficient(terms[t].first, terms[t].second, solution(t, 1) * unscale);
      }
      return;
    }
    double sum = 0.0;
    wcs.inverse_max_px = 0.0;
    for (size_t k = 0; k < grid.size(); ++k) {
      const Eigen::Vector2d back =
          forward[k] + Eigen::Vector2d(wcs.ap.Evaluate(forward[k].x(), forward[k].y()),
                                       wcs.bp.Evaluate(forward[k].x(), forward[k].y()));
      const double error = (back - offset[k]).norm();
      sum += error * error;
      wcs.inverse_max_px = std::max(wcs.inverse_max_px, error);
    }
    wcs.inverse_rms_px = std::sqrt(sum / grid.size());
  };
  fit_inverse(options.inverse_grid_cols, options.inverse_grid_rows, true);
  // Errors measured on a different grid than the fit's.
  fit_inverse(options.inverse_grid_cols + 16, options.inverse_grid_rows + 12, false);
  return wcs;
}

Eigen::Vector3d SipDirectionIcrs(const SipWcs& wcs, const Eigen::Vector2d& px0) {
  const Eigen::Vector2d uv = px0 + Eigen::Vector2d::Ones() - wcs.crpix;
  const Eigen::Vector2d corrected =
      uv + Eigen::Vector2d(wcs.a.Evaluate(uv.x(), uv.y()), wcs.b.Evaluate(uv.x(), uv.y()));
  const Eigen::Vector2d standard_rad = wcs.cd_deg * corrected / kDegPerRad;  // (xi, eta)
  const Eigen::Vector3d centre =
      UnitVectorFromRaDec(wcs.crval_deg.x() / kDegPerRad, wcs.crval_deg.y() / kDegPerRad);
  const Eigen::Vector3d east = Eigen::Vector3d::UnitZ().cross(centre).normalized();
  const Eigen::Vector3d north = centre.cross(east);
  return (centre + standard_rad.x() * east + standard_rad.y() * north).normalized();
}

std::string FitsSipHeader(const SipWcs& wcs, const std::map<std::string, std::string>& keywords,
                          bool newline_separated) {
  std::vector<std::string> cards;
  cards.push_back(Card("SIMPLE", "T", "file conforms to FITS standard"));
  cards.push_back(Card("BITPIX", "8", "no data"));
  cards.push_back(Card("NAXIS", "0", "header only; image size in IMAGEW, IMAGEH"));
  cards.push_back(Card("WCSAXES", "2", "number of WCS axes"));
  cards.push_back(Card("IMAGEW", std::to_string(wcs.naxis1), "image width, px"));
  cards.push_back(Card("IMAGEH", std::to_string(wcs.naxis2), "image height, px"));
  for (const auto& [key, value] : keywords) {
    if (!FitsStringValueFits(value))
      throw OptionsError("FITS-SIP header: the " + key.substr(0, 8) +
                         " value is not printable ASCII of at most 68 characters (one FITS card)");
    cards.push_back(Card(key.substr(0, 8), StringValue(value), ""));
  }
  cards.push_back(Card("CTYPE1", StringValue("RA---TAN-SIP"), "TAN projection + SIP distortion"));
  cards.push_back(Card("CTYPE2", StringValue("DEC--TAN-SIP"), "TAN projection + SIP distortion"));
  cards.push_back(Card("CUNIT1", StringValue("deg"), ""));
  cards.push_back(Card("CUNIT2", StringValue("deg"), ""));
  cards.push_back(Card("RADESYS", StringValue("ICRS"), "apparent directions in ICRS axes"));
  cards.push_back(Card("CRPIX1", NumberValue(wcs.crpix.x()), "reference pixel, 1-based"));
  cards.push_back(Card("CRPIX2", NumberValue(wcs.crpix.y()), "reference pixel, 1-based"));
  cards.push_back(Card("CRVAL1", NumberValue(wcs.crval_deg.x()), "RA of the boresight, deg"));
  cards.push_back(Card("CRVAL2", NumberValue(wcs.crval_deg.y()), "Dec of the boresight, deg"));
  cards.push_back(Card("LONPOLE", NumberValue(180.0), "native longitude of the pole, deg"));
  cards.push_back(Card("CD1_1", NumberValue(wcs.cd_deg(0, 0)), "deg / px"));
  cards.push_back(Card("CD1_2", NumberValue(wcs.cd_deg(0, 1)), "deg / px"));
  cards.push_back(Card("CD2_1", NumberValue(wcs.cd_deg(1, 0)), "deg / px"));
  cards.push_back(Card("CD2_2", NumberValue(wcs.cd_deg(1, 1)), "deg / px"));
  auto polynomial = [&](const std::string& name, const Polynomial2& p, int min_total_degree) {
    cards.push_back(Card(name + "_ORDER", std::to_string(p.degree()), "polynomial order"));
    for (int n = min_total_degree; n <= p.degree(); ++n)
      for (int q = 0; q <= n; ++q) {
        const double c = p.coefficient(n - q, q);
        if (c != 0.0) cards.push_back(Card(fmt::format("{}_{}_{}", name, n - q, q), NumberValue(c), ""));
      }
  };
  polynomial("A", wcs.a, 2);
  polynomial("B", wcs.b, 2);
  polynomial("AP", wcs.ap, 1);
  polynomial("BP", wcs.bp, 1);
  cards.push_back(Comment("Written by starcal " STARCAL_VERSION ": camera calibration + frame attitude."));
  cards.push_back(Comment("Sky = apparent direction (aberration included), ICRS axes."));
  cards.push_back(Comment(fmt::format("AP/BP inverse fit over the sensor: RMS {:.2e} px, max {:.2e} px.",
                                      wcs.inverse_rms_px, wcs.inverse_max_px)));
  std::string end = "END";
  end.resize(80, ' ');
  cards.push_back(end);
  std::string text;
  for (const auto& card : cards) text += newline_separated ? card + "\n" : card;
  if (!newline_separated) text.resize((text.size() + 2879) / 2880 * 2880, ' ');
  return text;
}

}  // namespace starcal::exports
