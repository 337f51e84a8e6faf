// starcal shard-start / shard-reduce / shard-step: the joint fit over shards (calibrate/shards.h)
// as files, for array jobs of a scheduler without Python (docs/calibration.md "Shards"):
//   starcal shard-start  shard_0.json --distortion-degree 5 --out camera_0.json
//   starcal shard-reduce shard_K.json --camera camera_I.json --out reduction_I_K.json   (one task per shard)
//   starcal shard-step   camera_I.json reduction_I_*.json --out camera_I+1.json          (until converged)
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "common.h"
#include "identify_args.h"
#include "starcal/calibrate/shards_json.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"
#include "starcal/pipeline/parity.h"
#include "starcal/pipeline/shard.h"

namespace starcal::cli {

namespace {
constexpr double kConvergedStepSigma = 1e-3;  // every parameter's step below this many sigmas
}  // namespace

Command AddShardStart(CLI::App& app) {
  auto* sub = app.add_subcommand("shard-start", "Write a start camera for the joint fit over shards "
                                                "(sensor centre, no distortion, the manifest's f)");
  struct Args {
    std::string manifest, out;
    int degree = 5;
    double focal_length_mm = 0;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("manifest", a->manifest, "A shard's manifest (its camera block is read)")->required();
  sub->add_option("--distortion-degree", a->degree, "Degree of the distortion polynomials")
      ->check(CLI::Range(0, 8))->capture_default_str();
  sub->add_option("--focal-length-mm", a->focal_length_mm, "Start f (default: the manifest's camera)")
      ->check(CLI::Range(0.1, 10000.0));
  sub->add_option("--out", a->out, "Camera file (JSON)")->required();
  Runner run = [a]() {
    const series::Manifest m = ReadManifestForCommand(a->manifest);
    const double f = a->focal_length_mm > 0 ? a->focal_length_mm : series::StartingFocalLengthMm(m.camera);
    const camera::SensorGeometry sensor =
        pipeline::SensorOf(m, m.camera.parity == Parity::kFlipped ? Parity::kFlipped : Parity::kNormal);
    const calibrate::ShardCamera c = calibrate::ShardCamera::Start(a->degree, f, sensor);
    WriteFileAtomic(a->out, calibrate::ShardCameraJson(c).dump(2) + "\n");
    std::printf("start camera: degree %d, f %.6f mm, %zu parameters -> %s\n", a->degree, f,
                static_cast<size_t>(c.parameters.size()), a->out.c_str());
    return 0;
  };
  return {sub, run};
}

Command AddShardReduce(CLI::App& app) {
  auto* sub = app.add_subcommand("shard-reduce", "Identify a shard's frames and write its reduced normal "
                                                 "equations at a camera (one array-job task)");
  struct Args {
    std::string manifest, camera, out, loss;
    double outlier_sigma = 5.0, sigma_floor_px = 0.0;
    IdentifyArgs id;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("manifest", a->manifest, "The shard's manifest (JSON)")->required();
  sub->add_option("--camera", a->camera, "Camera file (shard-start's or shard-step's)")->required();
  sub->add_option("--out", a->out, "Reduction file (JSON)")->required();
  sub->add_option("--loss", a->loss, "Robust loss: huber (default), cauchy, none")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}));
  sub->add_option("--outlier-sigma", a->outlier_sigma, "Reject stars beyond this many robust sigmas of the shard")
      ->check(CLI::Range(2.0, 100.0))->capture_default_str();
  sub->add_option("--sigma-floor-px", a->sigma_floor_px, "Per-star sigma floor (px)")
      ->check(CLI::Range(0.0, 10.0))->capture_default_str();
  AddIdentifyArgs(sub, &a->id);
  Runner run = [a]() {
    const calibrate::ShardCamera at = calibrate::ShardCameraFromJson(ReadJsonFile(a->camera), a->camera);
    const series::Manifest m = ReadManifestForCommand(a->manifest);
    const pipeline::IdentifyOptions options = MakeIdentifyOptions(a->id);
    pipeline::CheckDetectionOptionsApply(m, options);
    pipeline::CalibrationOptions c;
    c.distortion_degree = at.distortion_degree;
    c.outlier_sigma = a->outlier_sigma;
    c.sigma_floor_px = a->sigma_floor_px;
    pipeline::RobustLoss loss;
    if (pipeline::RobustLossFromName(a->loss, &loss)) c.loss = loss;  // (CLI11 admits only the names)
    const catalog::Catalog cat = LoadCatalogFor(m, a->id.quiet);
    const pipeline::IdentifiedShard shard = pipeline::IdentifyShard(m, cat, options);
    for (const auto& w : shard.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (shard.frames.empty()) throw NothingIdentifiedError(m.path + ": no frame of the shard could be identified");
    const calibrate::ShardReduction r = shard.Reduce(at, c);
    WriteFileAtomic(a->out, calibrate::ShardReductionJson(r).dump() + "\n");
    std::printf("shard %s: %d of %d frames used, %d stars (%d rejected), cost %.6g -> %s\n", m.path.c_str(),
                r.frames_used, r.frames, r.observations, r.rejected, r.cost, a->out.c_str());
    return 0;
  };
  return {sub, run};
}

Command AddShardStep(CLI::App& app) {
  auto* sub = app.add_subcommand("shard-step", "Sum the shards' reductions at a camera and write the next camera "
                                               "(Gauss-Newton step, with sigma and convergence)");
  struct Args {
    std::string camera, out;
    std::vector<std::string> reductions;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("camera", a->camera, "The camera the reductions were made at")->required();
  sub->add_option("reductions", a->reductions, "The shards' reduction files")->required();
  sub->add_option("--out", a->out, "Next camera file (JSON)")->required();
  Runner run = [a]() {
    const calibrate::ShardCamera at = calibrate::ShardCameraFromJson(ReadJsonFile(a->camera), a->camera);
    calibrate::ShardReduction sum;
    for (const std::string& path : a->reductions) {
      const calibrate::ShardReduction r = calibrate::ShardReductionFromJson(ReadJsonFile(path), path);
      if (r.distortion_degree != at.distortion_degree || r.gradient.size() != at.parameters.size())
        throw InputError(path, "made at another camera's degree than " + a->camera);
      sum += r;
    }
    const calibrate::ShardCamera next = calibrate::StepShardCamera(at, sum);
    const Eigen::VectorXd sigma = calibrate::ShardCovariance(sum).diagonal().cwiseMax(0).cwiseSqrt();
    const Eigen::VectorXd step = next.parameters - at.parameters;
    const double largest = (step.array().abs() / sigma.array()).maxCoeff();
    const bool converged = largest < kConvergedStepSigma;
    const nlohmann::json extra = {
        {"sigma", std::vector<double>(sigma.data(), sigma.data() + sigma.size())},
        {"step", std::vector<double>(step.data(), step.data() + step.size())},
        {"converged", converged},
        {"cost", sum.cost},
        {"observations", sum.observations},
        {"frames_used", sum.frames_used}};
    WriteFileAtomic(a->out, calibrate::ShardCameraJson(next, extra).dump(2) + "\n");
    std::printf("%zu shards, %d frames, %d stars: f = %.6f mm +- %.4f um, largest step %.2e sigma%s -> %s\n",
                a->reductions.size(), sum.frames_used, sum.observations, next.parameters[2], sigma[2] * 1e3, largest,
                converged ? " (converged)" : "", a->out.c_str());
    return 0;
  };
  return {sub, run};
}

}  // namespace starcal::cli
