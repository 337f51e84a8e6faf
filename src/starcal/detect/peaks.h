#pragma once
// Peaks of connected components (detect.cc's step 4, deblending) and the pixel helpers of the
// star loop: box sums, the brightest pixel near a peak, prefetching a star's window.
#include <cstddef>
#include <vector>

#include "starcal/detect/background.h"
#include "starcal/detect/segment.h"
#include "starcal/image/image.h"

namespace starcal::detect {

// A peak to centroid: a component's brightest box sum, or one of several (deblended).
struct Peak {
  int x, y;
  bool blended;
  int group = -1;  // peaks of one component share a group (index into the peak list of its first)
};

// Sum of the 3 x 3 pixels around (x, y).
double BoxSum(const image::Image& image, int x, int y);

// Appends the peaks of component `c` to *peaks: its main peak, and local maxima of the box sum
// prominent by more than 3 noise and 5 % of their height over the path to it (all flagged
// blended and given one group when there are several).
void ComponentPeaks(const image::Image& image, const BackgroundMap& background, const Component& c,
                    double threshold_sigma, std::vector<Peak>* peaks);

// Asks the memory system for the pixels of rows [y0, y1] x columns [x0, x1] (clamped).
void Prefetch(const image::Image& image, int x0, int x1, int y0, int y1);

// How many components or stars ahead their pixels are prefetched.
constexpr size_t kPrefetchAhead = 6;

// Moves (x, y) to the brightest pixel of its 3 x 3 neighbourhood, inside the image.
void BrightestNear(const image::Image& image, int* x, int* y);

}  // namespace starcal::detect
