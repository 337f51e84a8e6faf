#pragma once
// The pipeline's inputs from Python (bind_pipeline.cc), shared by starcal.identify,
// starcal.calibrate, starcal.run and starcal.Shard (bind_shards.cc).
#include <memory>

#include "bind_common.h"
#include "starcal/catalog/catalog.h"
#include "starcal/pipeline/run.h"
#include "starcal/series/manifest.h"

namespace starcal::python {

// A manifest from a path, or from a dict of the manifest's JSON whose frames may give
// 'detections' as a dict of arrays (starcal.detect's) and 'image' as a 2-D numpy array.
series::Manifest ManifestFromPython(const py::handle& manifest);
// The catalogue: `catalog` (a starcal.Catalog) when given, else the manifest's catalogue block.
std::shared_ptr<const catalog::Catalog> CatalogFor(const series::Manifest& m, const py::handle& catalog);
// The identification options of keyword arguments named like the CLI's; the keys used are
// removed from `kwargs`.
pipeline::IdentifyOptions IdentifyOptionsFrom(py::dict& kwargs);
// The calibration options of keyword arguments named like the CLI's (method "joint" or
// "stepwise"); the keys used are removed from `kwargs`.
pipeline::CalibrationOptions CalibrationOptionsFrom(const std::string& method, py::dict& kwargs);
// Throws OptionsError naming the first key left in `kwargs` (an option `function` does not know).
void RefuseUnknown(const py::dict& kwargs, const char* function);

}  // namespace starcal::python
