#pragma once
// The outcome of starcal.calibrate / starcal.run as Python sees it: the pipeline's RunResult and
// its per-frame and per-star tables as dicts of numpy arrays.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bind_common.h"
#include "starcal/pipeline/run.h"

namespace starcal::python {

// What starcal.calibrate and starcal.run return.
struct PyRun {
  pipeline::RunResult run;
  double pixel_pitch_um = 0.0;
  nlohmann::json provenance;
  std::vector<std::string> written;  // files written by starcal.run
};

// Per-frame table of a run: one entry per manifest frame.
py::dict FramesTable(const PyRun& run);
// Per-star table of a run: every identified star of the calibrated frames.
py::dict StarsTable(const PyRun& run);

}  // namespace starcal::python
