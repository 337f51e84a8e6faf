// Speed of DetectStars on a full OG-VT frame (5120 x 3840, 16-bit) with ~1000 stars, one core.
#include <benchmark/benchmark.h>


#include <random>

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
// The same frame with a bad-pixel mask of 500 pixels (the series hot-pixel map's size on a
// 20 Mpx sensor; range(0) = 1) or an empty mask (range(0) = 0): the cost of the masked path
// (a copy of the frame with the masked pixels filled, mask lookups in the star windows).
void BM_DetectStarsMasked(benchmark::State& state) {
  const starcal::image::Image& frame = Frame();
  starcal::detect::DetectOptions options;
  options.fwhm_guess_px = 2.0;
  options.gain_e_per_adu = 1.0;
  starcal::image::PixelMask mask(frame.width_px(), frame.height_px());
  std::mt19937 rng(5);
  for (int i = 0; i < 500 * state.range(0); ++i) mask.Set(rng() % frame.width_px(), rng() % frame.height_px());
  size_t stars = 0;
  for (auto _ : state) {
    const auto found = starcal::detect::DetectStars(frame, options, nullptr, &mask);
    stars = found.size();
    benchmark::DoNotOptimize(found.data());
  }
  state.counters["stars"] = static_cast<double>(stars);
  state.SetLabel(state.range(0) ? "psf-fit, 500 masked pixels" : "psf-fit, empty mask");
}
BENCHMARK(BM_DetectStarsMasked)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The 500-pixel mask on a frame handed over (DetectStars(Image&&), as the pipeline does after
// reading a file): masked pixels filled in place, no copy (the copy is made outside the timing).
void BM_DetectStarsMaskedInPlace(benchmark::State& state) {
  starcal::detect::DetectOptions options;
  options.fwhm_guess_px = 2.0;
  options.gain_e_per_adu = 1.0;
  starcal::image::PixelMask mask(Frame().width_px(), Frame().height_px());
  std::mt19937 rng(5);
  for (int i = 0; i < 500; ++i) mask.Set(rng() % Frame().width_px(), rng() % Frame().height_px());
  for (auto _ : state) {
    state.PauseTiming();
    starcal::image::Image frame = Frame();
    state.ResumeTiming();
    const auto found = starcal::detect::DetectStars(std::move(frame), options, nullptr, &mask);
    benchmark::DoNotOptimize(found.data());
  }
  state.SetLabel("psf-fit, 500 masked pixels, in place");
}
BENCHMARK(BM_DetectStarsMaskedInPlace)->Unit(benchmark::kMillisecond);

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
