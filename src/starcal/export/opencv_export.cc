#include "starcal/export/opencv_export.h"

#include <Eigen/LU>
#include <ceres/ceres.h>
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "starcal/core/error.h"

namespace starcal::exports {
namespace {

// OpenCV's projection of a normalised point with K and the 8 coefficients (see header).
template <typename T>
void ProjectOpenCv(const T* k_matrix, const T* dist, const T& xn, const T& yn, T* x_px, T* y_px) {
  const T r2 = xn * xn + yn * yn;
  const T numerator = 1.0 + r2 * (dist[0] + r2 * (dist[1] + r2 * dist[4]));
  const T denominator = 1.0 + r2 * (dist[5] + r2 * (dist[6] + r2 * dist[7]));
  const T g = numerator / denominator;
  const T& p1 = dist[2];
  const T& p2 = dist[3];
  const T xd = xn * g + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn) + r2 * (dist[8] + r2 * dist[9]);
  const T yd = yn * g + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn + r2 * (dist[10] + r2 * dist[11]);
  *x_px = k_matrix[0] * xd + k_matrix[2];
  *y_px = k_matrix[1] * yd + k_matrix[3];
}

// Residual (px) of one grid pixel: OpenCV projection of its starcal direction minus the pixel.
struct ProjectionResidual {
  ProjectionResidual(const Eigen::Vector2d& normalised, const Eigen::Vector2d& px)
      : normalised_(normalised), px_(px) {}
  template <typename T>
  bool operator()(const T* k_matrix, const T* dist, T* residual) const {
    T x, y;
    ProjectOpenCv(k_matrix, dist, T(normalised_.x()), T(normalised_.y()), &x, &y);
    residual[0] = x - px_.x();
    residual[1] = y - px_.y();
    return true;
  }
  Eigen::Vector2d normalised_, px_;
};

// Fits K and the coefficients over the grid; rational frees k4..k6, thin_prism s1..s4.
OpenCvCamera Fit(const camera::CameraModel& model, const std::vector<Eigen::Vector2d>& grid_px,
                 const OpenCvCamera& start, bool rational, bool thin_prism) {
  OpenCvCamera cam = start;
  cam.rational = rational;
  cam.thin_prism = thin_prism;
  double k_matrix[4] = {cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px};
  double dist[12];
  for (int i = 0; i < 12; ++i) dist[i] = cam.distortion[i];
  std::vector<int> fixed;
  if (!rational) fixed.insert(fixed.end(), {5, 6, 7});
  if (!thin_prism) fixed.insert(fixed.end(), {8, 9, 10, 11});
  for (int i : fixed) dist[i] = 0.0;
  ceres::Problem problem;
  for (const auto& px : grid_px) {
    const Eigen::Vector2d normalised = model.TangentPlaneMm(px) / model.focal_length_mm;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ProjectionResidual, 2, 4, 12>(
            new ProjectionResidual(normalised, px)),
        nullptr, k_matrix, dist);
  }
  if (!fixed.empty()) problem.SetManifold(dist, new ceres::SubsetManifold(12, fixed));
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable())
    throw SolveError("OpenCV distortion fit failed: " + summary.BriefReport());
  cam.fx_px = k_matrix[0];
  cam.fy_px = k_matrix[1];
  cam.cx_px = k_matrix[2];
  cam.cy_px = k_matrix[3];
  for (int i = 0; i < 12; ++i) cam.distortion[i] = dist[i];
  return cam;
}

// Smallest value of the rational denominator over the normalised radii of the grid.
double MinDenominator(const OpenCvCamera& cam, double max_r2) {
  double smallest = 1.0;
  for (int i = 0; i <= 200; ++i) {
    const double r2 = max_r2 * 1.2 * i / 200.0;
    const auto& d = cam.distortion;
    smallest = std::min(smallest, 1.0 + r2 * (d[5] + r2 * (d[6] + r2 * d[7])));
  }
  return smallest;
}

}  // namespace

bool OpenCvFitOptions::IsValid(std::string* error) const {
  std::string problem;
  if (fit_grid_cols < 8 || fit_grid_rows < 8) problem = "fit grid must be at least 8 x 8";
  else if (check_grid_cols < 2 || check_grid_rows < 2) problem = "check grid must be at least 2 x 2";
  if (problem.empty()) return true;
  if (error != nullptr) *error = problem;
  return false;
}

Eigen::Vector2d OpenCvCamera::ProjectNormalised(const Eigen::Vector2d& normalised) const {
  const double k_matrix[4] = {fx_px, fy_px, cx_px, cy_px};
  Eigen::Vector2d px;
  ProjectOpenCv(k_matrix, distortion.data(), normalised.x(), normalised.y(), &px.x(), &px.y());
  return px;
}

std::optional<Eigen::Vector2d> OpenCvCamera::UndistortPixel(const Eigen::Vector2d& px) const {
  // Newton with a central-difference Jacobian, from the distortion-free guess.
  Eigen::Vector2d xn((px.x() - cx_px) / fx_px, (px.y() - cy_px) / fy_px);
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Eigen::Vector2d residual = ProjectNormalised(xn) - px;
    if (residual.norm() < 1e-10) return xn;
    Eigen::Matrix2d jacobian;
    const double h = 1e-7;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d step = Eigen::Vector2d::Zero();
      step[c] = h;
      jacobian.col(c) = (ProjectNormalised(xn + step) - ProjectNormalised(xn - step)) / (2 * h);
    }
    if (!(std::abs(jacobian.determinant()) > 0.0)) return std::nullopt;
    xn -= jacobian.inverse() * residual;
    if (!xn.allFinite()) return std::nullopt;
  }
  if ((ProjectNormalised(xn) - px).norm() < 1e-8) return xn;
  return std::nullopt;
}

OpenCvFitError MeasureOpenCvFit(const OpenCvCamera& opencv, const camera::CameraModel& model,
                                int cols, int rows) {
  OpenCvFitError e;
  const std::vector<Eigen::Vector2d> grid = camera::PixelGridPx(model.sensor, cols, rows);
  const double px_per_rad = model.focal_length_mm / model.sensor.pixel_pitch_mm();
  double sum_projection = 0.0, sum_undistortion = 0.0;
  for (const auto& px : grid) {
    const Eigen::Vector2d normalised = model.TangentPlaneMm(px) / model.focal_length_mm;
    const double projection = (opencv.ProjectNormalised(normalised) - px).norm();
    const auto undistorted = opencv.UndistortPixel(px);
    double angle_px = INFINITY;
    if (undistorted) {
      const Eigen::Vector3d ray = Eigen::Vector3d(undistorted->x(), undistorted->y(), 1.0);
      const Eigen::Vector3d truth = model.DirectionFromPixel(px);
      angle_px = std::atan2(ray.cross(truth).norm(), ray.dot(truth)) * px_per_rad;
    }
    sum_projection += projection * projection;
    sum_undistortion += angle_px * angle_px;
    e.projection_max_px = std::max(e.projection_max_px, projection);
    e.undistortion_max_px = std::max(e.undistortion_max_px, angle_px);
  }
  e.projection_rms_px = std::sqrt(sum_projection / grid.size());
  e.undistortion_rms_px = std::sqrt(sum_undistortion / grid.size());
  return e;
}

OpenCvCamera FitOpenCvCamera(const camera::CameraModel& model, const OpenCvFitOptions& options) {
  std::string problem;
  if (!options.IsValid(&problem)) throw OptionsError("OpenCV export options: " + problem);
  if (!model.IsValid(&problem)) throw OptionsError("OpenCV export: " + problem);
  OpenCvCamera start;
  start.image_width_px = model.sensor.width_px;
  start.image_height_px = model.sensor.height_px;
  // A flipped readout (sensor_geometry.h) is carried by a negative fx: x_px = fx x'' + cx with
  // fx = -f / pitch maps +X to decreasing columns, as the starcal model does; fy stays positive.
  start.fy_px = model.focal_length_mm / model.sensor.pixel_pitch_mm();
  start.fx_px = model.sensor.ColumnSign() * start.fy_px;
  const Eigen::Vector2d pp_px = model.principal_point_px();
  start.cx_px = pp_px.x();
  start.cy_px = pp_px.y();
  const std::vector<Eigen::Vector2d> grid =
      camera::PixelGridPx(model.sensor, options.fit_grid_cols, options.fit_grid_rows);
  double max_r2 = 0.0;
  for (const auto& px : grid)
    max_r2 = std::max(max_r2, (model.TangentPlaneMm(px) / model.focal_length_mm).squaredNorm());

  OpenCvCamera standard = Fit(model, grid, start, false, false);
  standard.fit_error = MeasureOpenCvFit(standard, model, options.check_grid_cols,
                                        options.check_grid_rows);
  if (options.distortion == OpenCvDistortion::kStandard) return standard;
  auto fit_measured = [&](bool rational, bool thin_prism) {
    OpenCvCamera cam = Fit(model, grid, standard, rational, thin_prism);
    cam.fit_error = MeasureOpenCvFit(cam, model, options.check_grid_cols, options.check_grid_rows);
    return cam;
  };
  if (options.distortion == OpenCvDistortion::kRational) return fit_measured(true, false);
  if (options.distortion == OpenCvDistortion::kThinPrism) return fit_measured(false, true);
  // Auto: a richer model only when it halves the maximum error (the rational one also with its
  // denominator well away from 0); of two such, the smaller error.
  OpenCvCamera best = standard;
  const double bar_px = 0.5 * standard.fit_error.projection_max_px;
  const OpenCvCamera rational = fit_measured(true, false);
  if (rational.fit_error.projection_max_px < bar_px && MinDenominator(rational, max_r2) > 0.5) best = rational;
  const OpenCvCamera prism = fit_measured(false, true);
  if (prism.fit_error.projection_max_px < std::min(bar_px, best.fit_error.projection_max_px)) best = prism;
  return best;
}

std::string OpenCvYaml(const OpenCvCamera& c, const std::string& source_note) {
  auto number = [](double v) { return fmt::format("{:.17g}", v); };
  std::string y = "%YAML:1.0\n---\n";
  y += "# OpenCV camera fitted by starcal " STARCAL_VERSION " to " + source_note + "\n";
  y += "# OpenCV model: undistorted normalised (X/Z, Y/Z) -> distorted pixel, 0-based pixels.\n";
  y += fmt::format("# Fit error over the sensor ({}): projection RMS {:.6f} px, max {:.6f} px;\n",
                   c.thin_prism ? "thin-prism model, 12 coefficients"
                   : c.rational ? "rational model, 8 coefficients"
                                : "standard model, 5 coefficients",
                   c.fit_error.projection_rms_px, c.fit_error.projection_max_px);
  y += fmt::format("# undistortion (ray angle in px) RMS {:.6f} px, max {:.6f} px.\n",
                   c.fit_error.undistortion_rms_px, c.fit_error.undistortion_max_px);
  if (c.fx_px < 0)
    y += "# Mirrored readout (parity flipped): fx < 0 maps camera +X to decreasing columns.\n";
  y += fmt::format("image_width: {}\nimage_height: {}\n", c.image_width_px, c.image_height_px);
  y += "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n";
  y += "   data: [ " + number(c.fx_px) + ", 0., " + number(c.cx_px) + ", 0., " + number(c.fy_px) +
       ", " + number(c.cy_px) + ", 0., 0., 1. ]\n";
  const int n = c.num_coefficients();
  y += fmt::format("distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: {}\n   dt: d\n", n);
  y += "   data: [ ";
  for (int i = 0; i < n; ++i) y += number(c.distortion[i]) + (i + 1 < n ? ", " : " ]\n");
  y += "distortion_model: \"" + std::string(c.thin_prism ? "thin_prism" : c.rational ? "rational" : "plumb_bob") + "\"\n";
  y += "fit_rms_px: " + number(c.fit_error.projection_rms_px) + "\n";
  y += "fit_max_px: " + number(c.fit_error.projection_max_px) + "\n";
  y += "undistortion_rms_px: " + number(c.fit_error.undistortion_rms_px) + "\n";
  y += "undistortion_max_px: " + number(c.fit_error.undistortion_max_px) + "\n";
  return y;
}

}  // namespace starcal::exports
