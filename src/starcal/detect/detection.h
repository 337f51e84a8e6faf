#pragma once
// A measured star image on a frame: the output of detection, or a row of a detections CSV.
#include <cstdint>
#include <limits>

namespace starcal::detect {

// Bit flags of a detection.
enum DetectionFlags : uint32_t {
  kFlagNone = 0,
  kFlagSaturated = 1u << 0,  // at least one pixel at full well / max value
  kFlagEdge = 1u << 1,       // touches the image border
  kFlagBlended = 1u << 2,    // close pair / deblended
  kFlagHotPixel = 1u << 3,   // single-pixel event (hot pixel, cosmic ray)
  kFlagElongated = 1u << 4,  // trail-like shape
  // Not shaped like the frame's point sources (detect/classify.h): its FWHM off the frame's
  // FWHM locus, its peak-to-flux ratio outside what that PSF gives at any sub-pixel phase, or
  // elongated. Noise clumps, extended or trailed objects; identification should prefer stars
  // without it.
  kFlagNotStar = 1u << 5,
  // Pixels of the fit window that the fitted PSF could not explain (a hot pixel or cosmic-ray
  // hit beside the star, detect/outliers.h) were masked and the star refitted without them.
  kFlagOutlierMasked = 1u << 6,
  // The star's window held masked pixels (the bad-pixel mask, the series hot-pixel map or
  // non-finite values, detect/detect.h): it was measured from its other pixels.
  kFlagMaskedPixel = 1u << 7,
};

// One measured star image, pixel coordinates per SPEC section 3 (0-based, pixel centres at
// integers, x = column, y = row).
struct Detection {
  double x_px = 0.0;      // energy centre, column (px)
  double y_px = 0.0;      // energy centre, row (px)
  double flux = 0.0;      // background-subtracted flux (ADU, or arbitrary units from a CSV)
  double snr = std::numeric_limits<double>::quiet_NaN();        // signal-to-noise ratio
  double fwhm_px = std::numeric_limits<double>::quiet_NaN();    // full width at half maximum (px)
  double sigma_px = std::numeric_limits<double>::quiet_NaN();   // 1-sigma position error per axis (px)
  uint32_t flags = kFlagNone;  // DetectionFlags
  // Brightest pixel above the local background (ADU), for the classification; NaN when not
  // measured (not written to detections CSVs).
  double peak_adu = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace starcal::detect
