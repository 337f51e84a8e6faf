// starcal.Shard and starcal.shard_step: the joint fit over shards of a series
// (calibrate/shards.h, pipeline/shard.h) for array jobs (Dask, Slurm; docs/python.md).
#include <memory>

#include "bind_common.h"
#include "pipeline_args.h"
#include "starcal/calibrate/shards.h"
#include "starcal/core/error.h"
#include "starcal/pipeline/shard.h"

namespace starcal::python {

namespace {

py::array_t<double> VectorArray(const Eigen::VectorXd& v) {
  py::array_t<double> a(v.size());
  for (py::ssize_t i = 0; i < v.size(); ++i) a.mutable_at(i) = v[i];
  return a;
}

py::array_t<double> MatrixArray(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  for (py::ssize_t i = 0; i < m.rows(); ++i)
    for (py::ssize_t j = 0; j < m.cols(); ++j) a.mutable_at(i, j) = m(i, j);
  return a;
}

Eigen::VectorXd VectorFrom(const py::handle& values, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values);
  if (!a || a.ndim() != 1) throw OptionsError(std::string(what) + ": expected a 1-D array of numbers");
  Eigen::VectorXd v(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v[i] = a.at(i);
  if (!v.allFinite()) throw OptionsError(std::string(what) + ": not finite");
  return v;
}

Eigen::MatrixXd MatrixFrom(const py::handle& values, int size, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(values);
  if (!a || a.ndim() != 2 || a.shape(0) != size || a.shape(1) != size)
    throw OptionsError(std::string(what) + ": expected a " + std::to_string(size) + " x " + std::to_string(size) +
                       " array");
  Eigen::MatrixXd m(size, size);
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j) m(i, j) = a.at(i, j);
  if (!m.allFinite()) throw OptionsError(std::string(what) + ": not finite");
  return m;
}

py::dict CameraToPython(const calibrate::ShardCamera& c) {
  py::dict d;
  d["distortion_degree"] = c.distortion_degree;
  d["parameters"] = VectorArray(c.parameters);
  return d;
}

calibrate::ShardCamera CameraFromPython(const py::handle& camera) {
  if (!py::isinstance<py::dict>(camera)) throw OptionsError("shard camera: expected a dict distortion_degree, parameters");
  const py::dict d = camera.cast<py::dict>();
  for (const char* key : {"distortion_degree", "parameters"})
    if (!d.contains(key)) throw OptionsError(std::string("shard camera: no '") + key + "'");
  calibrate::ShardCamera c;
  c.distortion_degree = d["distortion_degree"].cast<int>();
  c.parameters = VectorFrom(d["parameters"], "shard camera parameters");
  return c;
}

py::dict ReductionToPython(const calibrate::ShardReduction& r) {
  py::dict d;
  d["distortion_degree"] = r.distortion_degree;
  d["information"] = MatrixArray(r.information), d["gradient"] = VectorArray(r.gradient);
  d["cost"] = r.cost, d["chi2"] = r.chi2;
  d["frames"] = r.frames, d["frames_used"] = r.frames_used;
  d["observations"] = r.observations, d["rejected"] = r.rejected, d["sigma_known"] = r.sigma_known;
  return d;
}

calibrate::ShardReduction ReductionFromPython(const py::handle& reduction) {
  if (!py::isinstance<py::dict>(reduction)) throw OptionsError("shard reduction: expected a dict (Shard.reduce's)");
  const py::dict d = reduction.cast<py::dict>();
  for (const char* key : {"distortion_degree", "information", "gradient", "cost", "chi2", "frames", "frames_used",
                          "observations", "rejected", "sigma_known"})
    if (!d.contains(key)) throw OptionsError(std::string("shard reduction: no '") + key + "'");
  calibrate::ShardReduction r;
  r.distortion_degree = d["distortion_degree"].cast<int>();
  r.gradient = VectorFrom(d["gradient"], "shard reduction gradient");
  r.information = MatrixFrom(d["information"], static_cast<int>(r.gradient.size()), "shard reduction information");
  r.cost = d["cost"].cast<double>(), r.chi2 = d["chi2"].cast<double>();
  r.frames = d["frames"].cast<int>(), r.frames_used = d["frames_used"].cast<int>();
  r.observations = d["observations"].cast<int>(), r.rejected = d["rejected"].cast<int>();
  r.sigma_known = d["sigma_known"].cast<bool>();
  return r;
}

}  // namespace

void BindShards(py::module_& m) {
  py::class_<pipeline::IdentifiedShard, std::shared_ptr<pipeline::IdentifiedShard>>(
      m, "Shard",
      "The frames of one manifest, identified (the per-frame stages) and held for the joint fit over shards: "
      "Shard.reduce at a camera gives this shard's reduced normal equations, starcal.shard_step sums those of "
      "every shard and steps the camera. One Shard per worker of an array job (a Dask future, a Slurm task); "
      "only the camera (to the shards) and the reductions (back) cross between them. Give camera.parity in "
      "the manifests so that every shard agrees.")
      .def(py::init([](const py::object& manifest, const py::object& catalog, const py::kwargs& kw) {
             py::dict kwargs(kw);
             const pipeline::IdentifyOptions o = IdentifyOptionsFrom(kwargs);
             RefuseUnknown(kwargs, "Shard");
             const series::Manifest mf = ManifestFromPython(manifest);
             const std::shared_ptr<const catalog::Catalog> cat = CatalogFor(mf, catalog);
             py::gil_scoped_release release;
             return std::make_shared<pipeline::IdentifiedShard>(pipeline::IdentifyShard(mf, *cat, o));
           }),
           py::arg("manifest"), py::kw_only(), py::arg("catalog") = py::none(),
           "Identifies the frames of a manifest (path or dict, as starcal.calibrate takes) with the identification "
           "options of starcal.calibrate (threads, match_tolerance_px, ...).")
      .def_property_readonly("frames_identified", [](const pipeline::IdentifiedShard& s) { return s.frames.size(); },
                             "Identified frames held.")
      .def_property_readonly("frames_given", [](const pipeline::IdentifiedShard& s) { return s.frames_given; },
                             "Frames of the manifest.")
      .def_property_readonly("focal_length_mm", [](const pipeline::IdentifiedShard& s) { return s.focal_length_mm; },
                             "Mean focal length of the identification (mm): a start for the camera.")
      .def_property_readonly("warnings", [](const pipeline::IdentifiedShard& s) { return s.warnings; },
                             "Identification warnings, one line each.")
      .def(
          "start_camera",
          [](const pipeline::IdentifiedShard& s, int degree, const py::object& focal_length_mm) {
            const double f = focal_length_mm.is_none() ? s.focal_length_mm : focal_length_mm.cast<double>();
            if (degree < 0 || degree > 10) throw OptionsError("start_camera: degree must be in [0, 10]");
            return CameraToPython(calibrate::ShardCamera::Start(degree, f, s.sensor));
          },
          py::arg("distortion_degree"), py::arg("focal_length_mm") = py::none(),
          "A start camera (dict distortion_degree, parameters [u0_mm, v0_mm, f_mm, free distortion "
          "coefficients (um)...]): the sensor centre, no distortion, f the identified one unless given.")
      .def(
          "reduce",
          [](const pipeline::IdentifiedShard& s, const py::object& camera, const py::kwargs& kw) {
            py::dict kwargs(kw);
            const calibrate::ShardCamera at = CameraFromPython(camera);
            kwargs["distortion_degree"] = at.distortion_degree;
            pipeline::CalibrationOptions o = CalibrationOptionsFrom("joint", kwargs);
            RefuseUnknown(kwargs, "Shard.reduce");
            calibrate::ShardReduction r;
            {
              py::gil_scoped_release release;
              r = s.Reduce(at, o);
            }
            return ReductionToPython(r);
          },
          py::arg("camera"),
          "This shard's reduced normal equations at `camera` (a dict of start_camera / shard_step): the "
          "attitudes fitted with the camera held and eliminated. Returns a dict: distortion_degree, "
          "information (P, P), gradient (P), cost, chi2, frames, frames_used, observations, rejected, "
          "sigma_known. Options (keywords, as starcal.calibrate's): loss, outlier_sigma, sigma_floor_px.");

  m.def(
      "shard_step",
      [](const py::object& camera, const py::iterable& reductions) {
        const calibrate::ShardCamera at = CameraFromPython(camera);
        calibrate::ShardReduction sum;
        for (const py::handle& r : reductions) sum += ReductionFromPython(r);
        if (sum.information.size() == 0) throw OptionsError("shard_step: no reductions");
        const calibrate::ShardCamera next = calibrate::StepShardCamera(at, sum);
        py::dict d = CameraToPython(next);
        const Eigen::MatrixXd cov = calibrate::ShardCovariance(sum);
        d["covariance"] = MatrixArray(cov);
        d["step"] = VectorArray(next.parameters - at.parameters);
        d["sigma"] = VectorArray(cov.diagonal().cwiseMax(0).cwiseSqrt());
        d["cost"] = sum.cost;
        d["observations"] = sum.observations;
        return d;
      },
      py::arg("camera"), py::arg("reductions"),
      "Sums the shards' reductions at `camera` and takes the Gauss-Newton step: returns the next camera (dict "
      "distortion_degree, parameters) with the step, the covariance and sigma of the parameters at `camera` "
      "(from the summed reduction), the summed cost and observations. Iterate reduce -> shard_step until the "
      "step is far below sigma (a few iterations from a start camera).");
}

}  // namespace starcal::python
