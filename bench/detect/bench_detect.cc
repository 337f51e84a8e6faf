// Speed of DetectStars on a full OG-VT frame (5120 x 3840, 16-bit) with ~1000 stars, one core.
#include <benchmark/benchmark.h>


#include "starcal/detect/detect.h"
#include "starcal/image/render.h"
#include "ogvt_frame.h"

namespace {

using starcal::detect::CentroidMethod;

const starcal::image::Image& Frame() {
  static const starcal::image::Image frame = [] {
    return starcal::image::RenderStarImage(starcal::bench::RandomStars(5, 3e5, 6.0), starcal::bench::OgvtCamera(1));
  }();
  return frame;
}

// The same frame without its GAIN keyword: the gain is estimated from the frame
// (detect/gain_estimate.h) and the stars refitted with it.
const starcal::image::Image& FrameWithoutGain() {
  static const starcal::image::Image frame = [] {
    starcal::image::Image f = Frame();
    f.metadata().erase("GAIN");
    return f;
  }();
  return frame;
}

// DetectStars on `frame` per iteration, the star count as a counter.
void RunDetect(benchmark::State& state, const starcal::image::Image& frame,
               const starcal::detect::DetectOptions& options) {
  size_t stars = 0;
  for (auto _ : state) {
    const auto found = starcal::detect::DetectStars(frame, options, nullptr);
    stars = found.size();
    benchmark::DoNotOptimize(found.data());
  }
  state.counters["stars"] = static_cast<double>(stars);
}

void BM_DetectStars(benchmark::State& state) {
  starcal::detect::DetectOptions options;
  options.fwhm_guess_px = 2.0;
  options.gain_e_per_adu = 1.0;
  options.centroid = static_cast<CentroidMethod>(state.range(0));
  RunDetect(state, Frame(), options);
  state.SetLabel(starcal::detect::CentroidMethodName(options.centroid));
}
BENCHMARK(BM_DetectStars)
    ->Arg(static_cast<int>(CentroidMethod::kPsfFit))
    ->Arg(static_cast<int>(CentroidMethod::kWindowed))
    ->Arg(static_cast<int>(CentroidMethod::kFirstMoment))
    ->Unit(benchmark::kMillisecond);

void BM_DetectStarsNoGain(benchmark::State& state) {
  starcal::detect::DetectOptions options;
  options.fwhm_guess_px = 2.0;
  RunDetect(state, FrameWithoutGain(), options);
}
BENCHMARK(BM_DetectStarsNoGain)->Unit(benchmark::kMillisecond);

}  // namespace
