#include "starcal/pipeline/shard.h"

#include "starcal/core/error.h"
#include "starcal/pipeline/identify_frames.h"

namespace starcal::pipeline {

IdentifiedShard IdentifyShard(const series::Manifest& manifest, const catalog::Catalog& catalog,
                              const IdentifyOptions& options) {
  IdentifiedShard out;
  IdentifyOutcome outcome;
  std::vector<calibrate::FrameReport> reports = IdentifyFrames(manifest, catalog, options, nullptr, &outcome);
  out.warnings = outcome.warnings;
  out.parity = ResolveParity(manifest, &reports);
  out.sensor = SensorOf(manifest, out.parity.parity == Parity::kFlipped ? Parity::kFlipped : Parity::kNormal);
  out.focal_length_mm = MeanIdentifiedFocalLengthMm(reports, series::StartingFocalLengthMm(manifest.camera));
  out.frames_given = static_cast<int>(reports.size());
  std::vector<int> frame_of_report;
  out.frames = TakeCalibrationFrames(&reports, &frame_of_report);
  return out;
}

calibrate::ShardReduction IdentifiedShard::Reduce(const calibrate::ShardCamera& at,
                                                  const CalibrationOptions& options) const {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError(why);
  if (options.method != CalibrationMethod::kJoint) throw OptionsError("shards: the joint method only");
  if (options.select_degree) throw OptionsError("shards: the degree is the shard camera's, not chosen per shard");
  calibrate::JointOptions j = JointOptionsFor(options);
  j.intrinsics_per_series = false;
  j.distortion_degree = at.distortion_degree;
  calibrate::ShardReduction r = calibrate::ReduceShard(frames, sensor, at, j);
  r.frames = frames_given;  // the manifest's frames, identified or not
  return r;
}

}  // namespace starcal::pipeline
