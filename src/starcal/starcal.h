#pragma once
// starcal's public API in one include (docs/packaging.md): with the installed package,
//     find_package(starcal REQUIRED)  +  target_link_libraries(app PRIVATE starcal::starcal)
// and `#include <starcal/starcal.h>`. Every header below is installed under include/starcal/;
// a module's internal/ headers are not (no Ceres header is reachable from here).

// Errors thrown by the library (InputError: a file and its problem; OptionsError: bad options).
#include "starcal/core/error.h"

// Applying a calibration: the camera model (eq. 1: pixel <-> camera-frame unit vector) and its
// calibration.json form (camera::CameraModelFromJson, camera::ToJson).
#include "starcal/camera/camera_json.h"
#include "starcal/camera/camera_model.h"
// The applied calibration (camera model + temperature law + colour term + pixel phase):
// starcal::Calibration::Load, DirectionFromPixel, PixelFromDirection (= starcal map).
#include "starcal/calibration/calibration.h"

// Images and star detection: image::ReadImage (FITS, TIFF, PNG, JPEG), detect::DetectStars
// with detect::DetectOptions.
#include "starcal/detect/detect.h"
#include "starcal/detect/detect_options.h"
#include "starcal/detect/detection.h"
#include "starcal/image/image.h"
#include "starcal/image/image_io.h"

// Star identification: the catalogue, the pattern database and lost-in-space identification.
#include "starcal/catalog/catalog.h"
#include "starcal/identify/lost_in_space.h"
#include "starcal/identify/pattern_database.h"

// A series: its manifest (frames, times, camera hints) and detections CSV.
#include "starcal/series/detections_csv.h"
#include "starcal/series/manifest.h"

// The pipeline over a series: detection and identification of every frame, and the whole chain
// in memory, pipeline::Run(RunOptions, manifest, catalog) -> RunResult.
#include "starcal/pipeline/detect_frames.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/pipeline/run.h"
