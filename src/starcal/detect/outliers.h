#pragma once
// Pixels of a star's fit window that its fitted PSF model cannot explain: a hot pixel or a
// cosmic-ray hit beside the star (issue 17). Left in, one such pixel pulls a least-squares
// centroid by far more than its noise; masked, the fit sees the star alone.
#include <vector>

#include "starcal/detect/centroid.h"
#include "starcal/detect/detect_options.h"
#include "starcal/image/image.h"

namespace starcal::detect {

// Marks as unusable (window->usable = 0) the usable pixels whose value exceeds the model of
// `fit` (background + flux x pixel-integrated Gaussian) by more than k_sigma x their noise
// (sqrt(noise^2 + star / gain), as the fit weights them) and by more than `relative` x the
// model's star value there (so that a real PSF a little unlike a Gaussian keeps its core).
// Only excesses count: hot pixels and cosmic rays add charge. Returns the number masked; their
// frame positions are appended to `masked` when it is not null.
int MaskOutlierPixels(const Centroid& fit, double k_sigma, double relative, StarWindow* window,
                      std::vector<PixelXY>* masked = nullptr);

// Gives the pixels left out of `window` (usable 0: saturated, masked, outliers), except those
// marked in `keep_out` (e.g. nearer another peak; empty: none), the value of the model of `fit`
// and marks them usable. The moment centroids weigh every pixel of the window, so a hole would
// pull them (~0.15-0.3 px for one pixel beside the core); the PSF fit itself never needs this.
void CompleteWithModel(const Centroid& fit, const std::vector<char>& keep_out, StarWindow* window);

// Sharp pixels: brighter against their neighbours than any PSF allows (hot pixels and
// cosmic-ray tracks, one pixel wide; issue 17). For a pixel-integrated Gaussian of width s the
// mean m of a pixel's two neighbours along a row, or along a column, is at least rho e of the
// pixel's excess e, rho = exp(-1 / (2 (s^2 + 1/12))) (the 1-D profile's ratio is
// exp(-1/(2 s^2)) cosh(x / s^2) >= exp(-1/(2 s^2)); the 1/12 px^2 is the pixel's own width).
// A pixel is sharp when rho e - m > k_sigma x the noise of that difference along either axis;
// across a track or beside a hot pixel m is the background's, so they are.
struct SharpPixelTest {
  double rho = 0.128;          // from the narrowest PSF allowed (hot_pixel_min_sigma_px 0.4 px)
  double k_sigma = 5.0;        // significance of rho e - m
  double saturation_adu = 0;   // pixels at or above saturation - 0.5 are never sharp
  // For a PSF of sigma min_sigma_px (px), significance k_sigma, saturation level (ADU).
  static SharpPixelTest ForPsfSigma(double min_sigma_px, double k_sigma, double saturation_adu);
  // Whether (x, y) is sharp; level_adu and noise_adu the local background and its noise (ADU
  // per pixel), inv_gain 1 / gain (ADU/e; 0 = unknown: no photon noise of the pixels).
  bool IsSharp(const image::Image& image, int x, int y, double level_adu, double noise_adu, double inv_gain) const;
  // Whether each of the 4 row and column neighbours of (x, y) but (skip_x, skip_y) holds at least
  // rho of the pixel's excess, within k_sigma: as every neighbour of a PSF's pixel does, while a
  // pixel of a track two pixels wide in places has a neighbour at the background.
  bool EveryNeighbourPsfLike(const image::Image& image, int x, int y, double level_adu, double noise_adu,
                             double inv_gain, int skip_x, int skip_y) const;
};

// Marks as unusable (and appends to `masked`, when not null) the usable pixels of `window`
// that `test` finds sharp on `image`; returns how many.
int MaskSharpPixels(const image::Image& image, const SharpPixelTest& test, double level_adu, StarWindow* window,
                    std::vector<PixelXY>* masked = nullptr);

// A star beside a hot pixel or cosmic-ray hit at (hot_x, hot_y) that outshines it (the peak
// found was the hit): the brightest other pixel within radius_px (Chebyshev) that stands more
// than min_excess_adu above level_adu, whose 4 neighbours, the hit left out, average at least
// neighbour_ratio of its excess, as a PSF's do, and, with `sharp` (may be null), whose every
// neighbour is PSF-like (SharpPixelTest::EveryNeighbourPsfLike: not another pixel of a track).
// True with its position.
bool StarBesideHotPixel(const image::Image& image, int hot_x, int hot_y, int radius_px, double level_adu,
                        double min_excess_adu, double neighbour_ratio, int* star_x, int* star_y,
                        const SharpPixelTest* sharp = nullptr, double noise_adu = 0, double inv_gain = 0);

}  // namespace starcal::detect
