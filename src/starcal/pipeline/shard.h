#pragma once
// A shard of a series for the joint fit over shards (calibrate/shards.h; docs/calibration.md
// "Shards"): the frames of one manifest identified as pipeline::Run identifies them, held as
// calibration frames, reduced at the camera the driver sends. One shard per array job of a
// scheduler (Slurm, Dask through the Python bindings' starcal.Shard): the per-frame stages of
// a series too large for one machine.
#include <string>
#include <vector>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/shards.h"
#include "starcal/camera/sensor_geometry.h"
#include "starcal/catalog/catalog.h"
#include "starcal/pipeline/parity.h"
#include "starcal/pipeline/run.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

// The identified frames of one shard and what reducing them needs.
struct IdentifiedShard {
  std::vector<calibrate::CalibrationFrame> frames;  // the identified frames (status "ok")
  int frames_given = 0;                             // frames of the manifest
  camera::SensorGeometry sensor;                    // the manifest's sensor, parity resolved
  ParityResolution parity;                          // give camera.parity so that every shard agrees
  double focal_length_mm = 0.0;                     // mean identified f (the manifest's when absent)
  std::vector<std::string> warnings;                // from the identification, one line each

  // This shard's reduction at `at` with the joint fit's options of `options` (CalibrationOptions
  // of the joint method; its degree is `at`'s). Throws OptionsError for options shards cannot
  // apply (calibrate::ShardOptionsAreValid), SolveError when no frame is usable.
  calibrate::ShardReduction Reduce(const calibrate::ShardCamera& at, const CalibrationOptions& options) const;
};

// Identifies the frames of `manifest` (IdentifyFrames, ResolveParity) into an IdentifiedShard.
// Throws OptionsError for invalid options, InputError for unreadable frames as IdentifyFrames does.
IdentifiedShard IdentifyShard(const series::Manifest& manifest, const catalog::Catalog& catalog,
                              const IdentifyOptions& options);

}  // namespace starcal::pipeline
