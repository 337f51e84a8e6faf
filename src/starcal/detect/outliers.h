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

// A star beside a hot pixel or cosmic-ray hit at (hot_x, hot_y) that outshines it (the peak
// found was the hit): the brightest other pixel within radius_px (Chebyshev) that stands more
// than min_excess_adu above level_adu and whose 4 neighbours, the hit left out, average at
// least neighbour_ratio of its excess, as a PSF's do. True with its position.
bool StarBesideHotPixel(const image::Image& image, int hot_x, int hot_y, int radius_px, double level_adu,
                        double min_excess_adu, double neighbour_ratio, int* star_x, int* star_y);

}  // namespace starcal::detect
