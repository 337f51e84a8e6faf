#include "starcal/analysis/colour_model.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "starcal/calibration/calibration_schema.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/error.h"

namespace starcal::analysis {

using camera::PolynomialDistortion;
using nlohmann::json;

double ChiSquareSurvival(double x, int dof) {
  if (dof < 1) throw OptionsError("chi-square survival: dof must be >= 1");
  if (!(x > 0)) return 1.0;
  if (!std::isfinite(x)) return 0.0;
  // Q(a, y) = Gamma(a, y) / Gamma(a), a = dof / 2, y = x / 2 (Abramowitz & Stegun 6.5.29 series
  // for P = 1 - Q below y = a + 1, 6.5.31 continued fraction for Q above, evaluated by Lentz's
  // method).
  const double a = 0.5 * dof, y = 0.5 * x;
  const double log_prefactor = -y + a * std::log(y) - std::lgamma(a);
  constexpr double kTiny = 1e-300;
  if (y < a + 1) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= y / (a + n);
      sum += term;
      if (std::abs(term) < 1e-17 * std::abs(sum)) break;
    }
    return std::max(0.0, 1.0 - sum * std::exp(log_prefactor));
  }
  // Gamma(a, y) = e^-y y^a / (y + 1 - a - 1 (1 - a) / (y + 3 - a - 2 (2 - a) / (y + 5 - a - ...)))
  double b = y + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < 1e-16) break;
  }
  return std::exp(log_prefactor) * h;
}

ColourTest TestColourDependence(const SpectralClassAnalysis& sa, double max_p_value) {
  ColourTest t;
  std::vector<const ClassField*> fitted;
  for (const auto& c : sa.classes)
    if (c.ok && c.field.ok && c.field.normal.size() > 0) fitted.push_back(&c);
  t.classes = static_cast<int>(fitted.size());
  if (t.classes < 2) {
    t.reason = fmt::format("{} class(es) fitted; the colour test needs at least 2", t.classes);
    return t;
  }
  const int m = static_cast<int>(fitted.front()->field.cu.size());
  Eigen::MatrixXd n_sum = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd bu = Eigen::VectorXd::Zero(m), bv = Eigen::VectorXd::Zero(m);
  double rss = 0;
  for (const auto* c : fitted) {
    const auto& f = c->field;
    n_sum += f.normal;
    bu += f.normal * f.cu;
    bv += f.normal * f.cv;
    rss += f.sum_squares_um2;
    t.stars += f.stars;
  }
  // The common field over the union of the classes' stars: pooled normal equations. Its RSS
  // exceeds the per-class RSS by sum_c (a_c - a0)^T N_c (a_c - a0) per axis (exact algebra).
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(n_sum);
  const Eigen::VectorXd a0u = ldlt.solve(bu), a0v = ldlt.solve(bv);
  double extra = 0;
  for (const auto* c : fitted) {
    const Eigen::VectorXd du = c->field.cu - a0u, dv = c->field.cv - a0v;
    extra += du.dot(c->field.normal * du) + dv.dot(c->field.normal * dv);
  }
  const int residual_dof = 2 * t.stars - 2 * t.classes * m;
  if (residual_dof < 1 || !(rss > 0)) {
    t.reason = fmt::format("{} stars in {} classes: no residual degrees of freedom", t.stars, t.classes);
    return t;
  }
  const double var = rss / residual_dof;
  t.sigma_um = std::sqrt(var);
  t.chi2 = extra / var;
  t.dof = 2 * (t.classes - 1) * m;
  t.p_value = ChiSquareSurvival(t.chi2, t.dof);
  t.significant = t.p_value < max_p_value;
  t.ok = std::isfinite(t.chi2);
  if (!t.ok) t.reason = "colour test statistic not finite";
  return t;
}

ColourModel BuildColourModel(const SpectralClassAnalysis& sa, const camera::SensorGeometry& sensor,
                             double max_p_value) {
  ColourModel cm;
  cm.max_p_value = max_p_value;
  cm.radius_mm = sensor.NormalisationRadiusMm();
  cm.degree = sa.mean.degree;
  if (!sa.ok || !sa.mean.ok) {
    cm.reason = sa.reason.empty() ? "spectral-class fields not available" : sa.reason;
    return cm;
  }
  cm.test = TestColourDependence(sa, max_p_value);
  if (!cm.test.ok) {
    cm.reason = cm.test.reason;
    return cm;
  }
  if (!cm.test.significant) {
    cm.reason = fmt::format("no colour dependence: chi2 {:.1f} for {} dof, p = {:.3g} >= {:.3g}", cm.test.chi2,
                            cm.test.dof, cm.test.p_value, max_p_value);
    return cm;
  }
  cm.in_model = true;
  for (const auto& c : sa.classes) {
    if (!c.ok || !c.field.ok) continue;
    ClassCorrection cc;
    cc.spectral_class = c.spectral_class;
    cc.stars = c.stars;
    cc.du_um = -(c.field.cu - sa.mean.cu);
    cc.dv_um = -(c.field.cv - sa.mean.cv);
    cc.covariance_um2 = c.field.covariance - sa.mean.covariance;
    const EdgeDifference e = CornerRadialDifference(c.field, sa.mean, sensor, true);
    cc.edge_radial_um = e.radial_um;
    cc.edge_radial_sigma_um = e.sigma_um;
    cm.classes.push_back(cc);
  }
  return cm;
}

namespace {

std::vector<double> ToVector(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

json MatrixJson(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (int r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

json TestJson(const ColourModel& cm) {
  const auto& t = cm.test;
  json j = {{"statistic", "chi2 of per-class residual fields against one common field"},
            {"threshold_p_value", cm.max_p_value}, {"classes", t.classes}, {"stars", t.stars}};
  if (!t.ok) {
    j["reason"] = t.reason;
    return j;
  }
  j["chi2"] = t.chi2;
  j["dof"] = t.dof;
  j["p_value"] = t.p_value;
  j["residual_sigma_um"] = t.sigma_um;
  j["significant"] = t.significant;
  return j;
}

}  // namespace

json ColourModelJson(const ColourModel& cm) {
  namespace C = schema::colour_model;
  json j;
  j[C::kType] = cm.in_model ? C::kTypePerClassPolynomial : C::kTypeNone;
  if (!cm.in_model) j["reason"] = cm.reason;
  j["test"] = TestJson(cm);
  if (!cm.in_model) return j;
  j["sign"] = "corrected = measured + D(u, v) + dD_class(u, v)";
  j["reference"] = "the calibration's mix of star colours: a star of unknown class uses D alone";
  j[C::kDegree] = cm.degree;
  j[C::kNormalisationRadiusMm] = cm.radius_mm;
  json terms = json::array();
  for (int k = 0; k < PolynomialDistortion::NumTerms(cm.degree); ++k) {
    int i = 0, jj = 0;
    PolynomialDistortion::TermPowers(k, &i, &jj);
    terms.push_back(PolynomialDistortion::TermName(i, jj));
  }
  j["terms"] = terms;
  json classes = json::object();
  for (const auto& c : cm.classes)
    classes[std::string(1, c.spectral_class)] = {{"stars", c.stars},
                                                 {C::kDuUm, ToVector(c.du_um)},
                                                 {C::kDvUm, ToVector(c.dv_um)},
                                                 {"covariance_um2", MatrixJson(c.covariance_um2)},
                                                 {"edge_radial_vs_mean_um", c.edge_radial_um},
                                                 {"edge_radial_vs_mean_sigma_um", c.edge_radial_sigma_um}};
  j[C::kClasses] = classes;
  return j;
}

}  // namespace starcal::analysis
