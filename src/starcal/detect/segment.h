#pragma once
// Thresholding of the 3x3 box-summed image against the background map, and 8-connected
// components of the thresholded pixels found as row runs with union-find (no full-frame mask).
#include <vector>

#include "starcal/detect/background.h"
#include "starcal/image/image.h"

namespace starcal::detect {

// One 8-connected component of pixels whose 3x3 box sum exceeds 9 * level + k * 3 * noise.
struct Component {
  int x_min = 0, x_max = 0, y_min = 0, y_max = 0;  // bounding box (px, inclusive)
  int pixel_count = 0;
  int peak_x = 0, peak_y = 0;   // pixel where the box sum exceeds the threshold most
  float peak_excess = 0.0f;     // that box sum minus the threshold (ADU)
};

// Instruction set of the threshold pass over 16-bit images (every choice gives the same
// components; kAuto takes the widest the CPU has).
enum class Vectorization { kAuto, kAvx512, kAvx2, kScalar };

// True when this CPU can run `v` (kAuto and kScalar always).
bool CpuSupports(Vectorization v);

// Components of `image` above threshold_sigma (in units of the box-sum noise 3 * noise).
// Border rows and columns (where the 3x3 box is incomplete) are never set. Throws OptionsError
// when `vectorization` is not supported by this CPU.
std::vector<Component> FindComponents(const image::Image& image, const BackgroundMap& background, double threshold_sigma,
                                      Vectorization vectorization = Vectorization::kAuto);

}  // namespace starcal::detect
