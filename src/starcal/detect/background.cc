#include "starcal/detect/background.h"

#include <algorithm>
#include <cmath>

#include "starcal/core/error.h"
#include "starcal/detect/clipped_noise.h"
#include "starcal/detect/internal/target_clones.h"

namespace starcal::detect {
namespace {

constexpr int kMaxGridColumns = 512;  // on the stack in BackgroundMap::Row (more: on the heap)

// Std of a unit normal truncated at +-c (to undo the shrinkage of clipping).
double ClippedStdFactor(double c) {
  const double phi = std::exp(-0.5 * c * c) / std::sqrt(2.0 * M_PI);
  const double inside = std::erf(c / std::sqrt(2.0));
  return std::sqrt(std::max(1e-6, 1.0 - 2.0 * c * phi / inside));
}

double MedianOf(std::vector<float>& v, size_t n) {
  auto mid = v.begin() + n / 2;
  std::nth_element(v.begin(), mid, v.begin() + n);
  return *mid;
}

// Sums over the samples within [lo, hi], centred on `centre` (exact variance in float data).
struct ClippedSums {
  size_t count = 0;
  double sum = 0, sum2 = 0;
};

// Samples as a plain list (any data): order statistics by nth_element.
class SampleList {
 public:
  explicit SampleList(std::vector<float>* v) : v_(*v) {}
  size_t size() const { return v_.size(); }
  double Median() { return MedianOf(v_, v_.size()); }
  double MedianAbsDeviation(double centre) {
    deviation_.resize(v_.size());
    for (size_t i = 0; i < v_.size(); ++i) deviation_[i] = std::fabs(v_[i] - static_cast<float>(centre));
    return MedianOf(deviation_, deviation_.size());
  }
  ClippedSums Within(double lo, double hi, double centre) const {
    ClippedSums s;
    for (float value : v_) {
      if (value >= lo && value <= hi) {
        const double d = value - centre;
        s.sum += d;
        s.sum2 += d * d;
        ++s.count;
      }
    }
    return s;
  }

 private:
  std::vector<float>& v_;
  std::vector<float> deviation_;
};

// Integer samples as a histogram of [first, first + kBins) plus an overflow count: the same
// order statistics as SampleList in O(samples + bins), ~5x faster than nth_element.
class SampleHistogram {
 public:
  static constexpr int kBins = 4096;
  // Counts `n` samples of values in [lowest, highest]; false when they do not suit (the median
  // would overflow the bins).
  bool Fill(const uint16_t* v, size_t n, int lowest, int highest) {
    n_ = n;
    if (n_ == 0) return false;
    first_ = lowest;
    // Only the bins this tile can reach are cleared (a full clear per tile was ~7% of detection).
    used_ = std::min(kBins, highest - first_ + 1);
    counts_.resize(kBins);
    std::fill_n(counts_.begin(), used_, 0u);
    overflow_ = 0;
    for (size_t k = 0; k < n; ++k) {
      const int bin = v[k] - first_;
      if (bin >= kBins) ++overflow_; else ++counts_[bin];
    }
    return overflow_ < n_ / 2;
  }
  size_t size() const { return n_; }
  // True when the plain clipped statistics do not describe the samples: a noticeable share
  // stored as 0 (clipped at zero) or a noise of a few ADU, where the rounding to integers matters.
  bool NeedsClippedModel(double noise_adu) const {
    return (first_ == 0 && used_ > 0 && counts_[0] * 100 >= n_) || noise_adu < kQuantisedBelowAdu;
  }
  // The censored, quantised Gaussian of detect/clipped_noise.h fitted to the histogram.
  bool FitClipped(double clip, ClippedGaussianFit* fit) const {
    return FitClippedGaussian(counts_.data(), first_, used_, clip, fit);
  }
  // Below this noise (ADU) integer data is described by the quantised model.
  static constexpr double kQuantisedBelowAdu = 2.0;
  // The element of rank n/2, as nth_element would give.
  double Median() const {
    size_t below = 0;
    for (int b = 0; b < used_; ++b) {
      below += counts_[b];
      if (below > n_ / 2) return first_ + b;
    }
    return first_ + kBins;
  }
  double MedianAbsDeviation(double centre) const {
    const int c = static_cast<int>(centre) - first_;
    size_t inside = 0;
    for (int d = 0; d < kBins; ++d) {  // count of samples with |value - centre| <= d
      inside += Count(c + d) + (d > 0 ? Count(c - d) : 0);
      if (inside > n_ / 2) return d;
    }
    return kBins;
  }
  ClippedSums Within(double lo, double hi, double centre) const {
    ClippedSums s;
    // Clamped to the histogram before converting (lo, hi may be +-1e300).
    const double lo_value = std::max(lo, static_cast<double>(first_));
    const double hi_value = std::min(hi, static_cast<double>(first_ + used_ - 1));
    if (!(lo_value <= hi_value)) return s;
    const int b0 = static_cast<int>(std::ceil(lo_value)) - first_;
    const int b1 = static_cast<int>(std::floor(hi_value)) - first_;
    size_t count = 0;  // local sums (kept in registers, not in the returned struct)
    double sum = 0, sum2 = 0;
    for (int b = b0; b <= b1; ++b) {
      const double n = counts_[b], d = first_ + b - centre;
      count += counts_[b];
      sum += n * d;
      sum2 += n * d * d;
    }
    s.count = count;
    s.sum = sum;
    s.sum2 = sum2;
    return s;
  }

 private:
  size_t Count(int bin) const { return bin >= 0 && bin < used_ ? counts_[bin] : 0; }
  std::vector<unsigned> counts_;
  size_t n_ = 0, overflow_ = 0;
  int first_ = 0, used_ = 0;  // value of bin 0; bins [0, used_) are valid
};

// Sigma-clipped level and noise of samples; false if too few.
// Clipping is around the median of all samples at +-clip sigma, sigma re-estimated from the
// kept samples (corrected for the truncation) until stable.
template <typename Samples>
bool ClippedStats(Samples& samples, double clip, float* level, float* noise) {
  const size_t n = samples.size();
  if (n < 16) return false;
  const double median = samples.Median();
  double sigma = 1.4826 * samples.MedianAbsDeviation(median);
  if (!(sigma > 0.0)) {  // quantised, nearly constant data: plain std of all samples
    const ClippedSums all = samples.Within(-1e300, 1e300, median);
    sigma = std::sqrt(std::max(0.0, all.sum2 / n - (all.sum / n) * (all.sum / n)));
    if (!(sigma > 0.0)) {
      *level = static_cast<float>(median);
      *noise = 0.0f;
      return true;
    }
  }
  const double shrink = ClippedStdFactor(clip);
  double mean = median;
  for (int iteration = 0; iteration < 6; ++iteration) {
    const ClippedSums kept = samples.Within(median - clip * sigma, median + clip * sigma, median);
    if (kept.count < 16) break;
    mean = median + kept.sum / kept.count;
    const double variance = kept.sum2 / kept.count - (kept.sum / kept.count) * (kept.sum / kept.count);
    const double new_sigma = std::sqrt(std::max(0.0, variance)) / shrink;
    const bool stable = std::fabs(new_sigma - sigma) < 1e-3 * sigma;
    sigma = new_sigma;
    if (stable) break;
  }
  // Level: the clipped mean. (SExtractor's mode estimate 2.5 median - 1.5 mean has ~2.5x its
  // scatter on quantised data; at a 3x3 box-sum threshold a level error d per pixel moves the
  // threshold by 3 d / noise box-sum sigmas, so precision matters more than robustness to the
  // few star pixels left inside the clip.)
  const double mode = mean;
  *level = static_cast<float>(mode);
  *noise = static_cast<float>(sigma);
  return true;
}

template <typename T>
void SampleTile(const image::Image& image, const T* (*row_of)(const image::Image&, int), int x0, int x1, int y0,
                int y1, double saturation, std::vector<float>* samples, long long* sampled, long long* saturated) {
  const int stride_x = std::max(1, (x1 - x0) / 20), stride_y = std::max(1, (y1 - y0) / 20);  // ~400 samples
  samples->clear();
  for (int y = y0 + stride_y / 2; y < y1; y += stride_y) {
    const T* row = row_of(image, y);
    for (int x = x0 + stride_x / 2; x < x1; x += stride_x) {
      const float v = static_cast<float>(row[x]);
      ++*sampled;
      if (v >= saturation) {
        ++*saturated;
        continue;
      }
      samples->push_back(v);
    }
  }
}

// Samples of the tiles of one row of tiles of a 16-bit image, with their range.
struct TileSamples {
  std::vector<uint16_t> values;  // values[0, count)
  int count = 0;
  int lowest = 0, highest = 0;
};

// The sampling of SampleTile (the same pixels in the same order per tile) for all tiles of the
// tile row [y0, y1) at once, reading each sampled image row left to right (one sequential pass
// per row instead of a short piece of it per tile).
void SampleTileRowU16(const image::Image& image, int y0, int y1, int tile, double saturation,
                      std::vector<TileSamples>* tiles, long long* sampled, long long* saturated) {
  const int width = image.width_px(), nx = static_cast<int>(tiles->size());
  const int stride_y = std::max(1, (y1 - y0) / 20);
  const int rows = (y1 - y0 - stride_y / 2 + stride_y - 1) / stride_y;
  // An integer value v is >= saturation exactly when v >= ceil(saturation).
  const double first_saturated = std::ceil(saturation);
  const int saturated_from = first_saturated > 65536.0 ? 65536 : first_saturated < 0.0 ? 0 : static_cast<int>(first_saturated);
  for (int i = 0; i < nx; ++i) {
    TileSamples& t = (*tiles)[i];
    const int x0 = i * tile, x1 = std::min(width, x0 + tile);
    const int stride_x = std::max(1, (x1 - x0) / 20);
    t.values.resize(static_cast<size_t>(rows) * ((x1 - x0) / stride_x + 1));
    t.count = 0;
    t.lowest = 65535;
    t.highest = 0;
  }
  long long saturated_count = 0, sampled_count = 0;
  for (int y = y0 + stride_y / 2; y < y1; y += stride_y) {
    const uint16_t* row = image.u16_row(y);
    // The next sampled row (of this tile row or the next one) is fetched while this one is
    // sampled: the sampling touches every cache line of a row and was waiting on memory.
    const int next_y = y + stride_y < y1 ? y + stride_y : y1 + stride_y / 2;
    if (next_y < image.height_px()) {
      const uint16_t* next = image.u16_row(next_y);
      for (int x = 0; x < width; x += 32) __builtin_prefetch(next + x);
    }
    for (int i = 0; i < nx; ++i) {
      const int x0 = i * tile, x1 = std::min(width, x0 + tile);
      const int stride_x = std::max(1, (x1 - x0) / 20);
      TileSamples& t = (*tiles)[i];
      uint16_t* out = t.values.data();
      int count = t.count, lowest = t.lowest, highest = t.highest;
      for (int x = x0 + stride_x / 2; x < x1; x += stride_x) {
        const int v = row[x];
        ++sampled_count;
        if (v >= saturated_from) {
          ++saturated_count;
          continue;
        }
        out[count++] = static_cast<uint16_t>(v);
        lowest = std::min(lowest, v);
        highest = std::max(highest, v);
      }
      t.count = count;
      t.lowest = lowest;
      t.highest = highest;
    }
  }
  *sampled += sampled_count;
  *saturated += saturated_count;
}

const float* F32Row(const image::Image& image, int y) { return image.f32_row(y); }

std::vector<double> TileCentres(int size, int tile, int count) {
  std::vector<double> centres(count);
  for (int i = 0; i < count; ++i) centres[i] = 0.5 * (i * tile + std::min(size, (i + 1) * tile) - 1);
  return centres;
}

// 3x3 median filter of a grid (edges use the neighbours that exist).
std::vector<float> MedianFilter3(const std::vector<float>& grid, int nx, int ny) {
  std::vector<float> out(grid.size());
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      float window[9];
      int n = 0;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, b = j + dj;
          if (a >= 0 && a < nx && b >= 0 && b < ny) window[n++] = grid[b * nx + a];
        }
      // Insertion sort of <= 9 values (the element of rank n/2, as nth_element would give).
      for (int k = 1; k < n; ++k)
        for (int m = k; m > 0 && window[m] < window[m - 1]; --m) std::swap(window[m], window[m - 1]);
      out[j * nx + i] = window[n / 2];
    }
  return out;
}

}  // namespace

BackgroundMap::BackgroundMap(const image::Image& image, int tile_px, double clip_sigma, double saturation_adu)
    : width_(image.width_px()), height_(image.height_px()), tile_(tile_px) {
  if (image.empty()) throw OptionsError("BackgroundMap: empty image");
  nx_ = (width_ + tile_ - 1) / tile_;
  ny_ = (height_ + tile_ - 1) / tile_;
  centre_x_ = TileCentres(width_, tile_, nx_);
  centre_y_ = TileCentres(height_, tile_, ny_);
  level_.assign(nx_ * ny_, 0.0f);
  noise_.assign(nx_ * ny_, 0.0f);
  latent_level_.assign(nx_ * ny_, 0.0f);
  latent_sigma_.assign(nx_ * ny_, 0.0f);
  clipped_.assign(nx_ * ny_, 0.0f);
  model_tile_.assign(nx_ * ny_, 0);
  std::vector<char> valid(nx_ * ny_, 0);
  std::vector<float> samples;
  SampleHistogram histogram;
  long long sampled = 0, saturated = 0;
  std::vector<TileSamples> tile_samples(image.is_integer() ? nx_ : 0);
  for (int j = 0; j < ny_; ++j) {
    const int y0 = j * tile_, y1 = std::min(height_, y0 + tile_);
    if (image.is_integer()) SampleTileRowU16(image, y0, y1, tile_, saturation_adu, &tile_samples, &sampled, &saturated);
    for (int i = 0; i < nx_; ++i) {
      float* level = &level_[j * nx_ + i];
      float* noise = &noise_[j * nx_ + i];
      if (image.is_integer()) {
        const TileSamples& t = tile_samples[i];
        if (histogram.Fill(t.values.data(), t.count, t.lowest, t.highest)) {
          valid[j * nx_ + i] = ClippedStats(histogram, clip_sigma, level, noise);
          latent_sigma_[j * nx_ + i] = *noise;
          latent_level_[j * nx_ + i] = *level;
          if (valid[j * nx_ + i] && histogram.NeedsClippedModel(*noise)) {
            // (No fit when all samples share one value: the plain statistics stand.)
            ClippedGaussianFit fit;
            if (histogram.FitClipped(clip_sigma, &fit)) ApplyClippedFit(fit, j * nx_ + i);
          }
          continue;
        }
        samples.assign(t.values.begin(), t.values.begin() + t.count);
      } else {
        const int x0 = i * tile_, x1 = std::min(width_, x0 + tile_);
        SampleTile<float>(image, F32Row, x0, x1, y0, y1, saturation_adu, &samples, &sampled, &saturated);
      }
      SampleList list(&samples);
      valid[j * nx_ + i] = ClippedStats(list, clip_sigma, level, noise);
      latent_sigma_[j * nx_ + i] = *noise;
      latent_level_[j * nx_ + i] = *level;
    }
  }
  saturated_fraction_ = sampled > 0 ? static_cast<double>(saturated) / sampled : 0.0;
  // Tiles without enough unsaturated samples take the median of the valid ones.
  std::vector<float> good_level, good_noise;
  for (size_t k = 0; k < valid.size(); ++k)
    if (valid[k]) { good_level.push_back(level_[k]); good_noise.push_back(noise_[k]); }
  float fill_level = static_cast<float>(saturation_adu), fill_noise = 1.0f;
  if (!good_level.empty()) {
    fill_level = static_cast<float>(MedianOf(good_level, good_level.size()));
    fill_noise = static_cast<float>(MedianOf(good_noise, good_noise.size()));
  }
  for (size_t k = 0; k < valid.size(); ++k)
    if (!valid[k]) { level_[k] = fill_level; noise_[k] = fill_noise; }
  // 3x3 median filter of the grid, applied only to tiles that differ from their neighbours'
  // median by more than 0.3 of their noise (tiles pulled by bright stars), so that a real
  // smooth structure such as a vignetting dome is not flattened (SExtractor's
  // BACK_FILTERTHRESH plays the same role).
  const std::vector<float> level_filtered = MedianFilter3(level_, nx_, ny_);
  const std::vector<float> noise_filtered = MedianFilter3(noise_, nx_, ny_);
  for (size_t k = 0; k < level_.size(); ++k) {
    if (std::fabs(level_[k] - level_filtered[k]) > 0.3f * noise_filtered[k]) {
      level_[k] = level_filtered[k];
      noise_[k] = noise_filtered[k];
    }
  }
  for (float& n : noise_) n = std::max(n, 1e-3f);  // a zero-noise map would make every bump a star
  SummariseNoiseModel(valid);
  std::vector<float> all = level_;
  median_level_ = MedianOf(all, all.size());
  all = noise_;
  median_noise_ = MedianOf(all, all.size());
  // Per column, the tile to its left and the interpolation weight (rows are built on demand).
  column_tile_.resize(width_);
  column_weight_.resize(width_);
  for (int x = 0; x < width_; ++x) {
    double t;
    GridCoordinate(centre_x_, x, &column_tile_[x], &t);
    column_weight_[x] = static_cast<float>(t);
  }
}

void BackgroundMap::GridCoordinate(const std::vector<double>& centres, double v, int* i0, double* t) {
  const int n = static_cast<int>(centres.size());
  if (n == 1 || v <= centres.front()) { *i0 = 0; *t = 0.0; return; }
  if (v >= centres.back()) { *i0 = n - 1; *t = 0.0; return; }
  int i = static_cast<int>(std::upper_bound(centres.begin(), centres.end(), v) - centres.begin()) - 1;
  *i0 = i;
  *t = (v - centres[i]) / (centres[i + 1] - centres[i]);
}

double BackgroundMap::Interpolate(const std::vector<float>& grid, double x_px, double y_px) const {
  int i0, j0;
  double tx, ty;
  GridCoordinate(centre_x_, x_px, &i0, &tx);
  GridCoordinate(centre_y_, y_px, &j0, &ty);
  const int i1 = std::min(i0 + 1, nx_ - 1), j1 = std::min(j0 + 1, ny_ - 1);
  const double top = (1 - tx) * grid[j0 * nx_ + i0] + tx * grid[j0 * nx_ + i1];
  const double bottom = (1 - tx) * grid[j1 * nx_ + i0] + tx * grid[j1 * nx_ + i1];
  return (1 - ty) * top + ty * bottom;
}

void BackgroundMap::RowInterval(int y, int* j0, int* j1, int* row_start, int* row_end) const {
  if (ny_ == 1 || y <= centre_y_.front()) {
    *j0 = *j1 = 0;
    *row_start = 0;
    *row_end = ny_ == 1 ? height_ - 1 : static_cast<int>(std::floor(centre_y_.front()));
    return;
  }
  if (y >= centre_y_.back()) {
    *j0 = *j1 = ny_ - 1;
    *row_start = static_cast<int>(std::ceil(centre_y_.back()));
    *row_end = height_ - 1;
    return;
  }
  double t;
  GridCoordinate(centre_y_, y, j0, &t);
  *j1 = *j0 + 1;
  *row_start = static_cast<int>(std::ceil(centre_y_[*j0]));
  *row_end = std::min(height_ - 1, static_cast<int>(std::ceil(centre_y_[*j1])) - 1);
  if (*row_end < y) *row_end = y;
}

void BackgroundMap::Row(int y, float level_weight, float noise_weight, float* out) const {
  int j0, j1, start, end;
  RowInterval(y, &j0, &j1, &start, &end);
  double t = 0.0;
  if (j1 != j0) t = (y - centre_y_[j0]) / (centre_y_[j1] - centre_y_[j0]);
  const float a = static_cast<float>(1 - t), b = static_cast<float>(t);
  const float* l0 = &level_[j0 * nx_];
  const float* l1 = &level_[j1 * nx_];
  const float* n0 = &noise_[j0 * nx_];
  const float* n1 = &noise_[j1 * nx_];
  // The combination at each grid column of this row first, then linear in x between them.
  float combined[kMaxGridColumns];
  std::vector<float> combined_heap;
  float* at_column = combined;
  if (nx_ > kMaxGridColumns) {
    combined_heap.resize(nx_);
    at_column = combined_heap.data();
  }
  for (int i = 0; i < nx_; ++i)
    at_column[i] = level_weight * (a * l0[i] + b * l1[i]) + noise_weight * (a * n0[i] + b * n1[i]);
  for (int x = 0; x < width_; ++x) {
    const int i0 = column_tile_[x], i1 = std::min(i0 + 1, nx_ - 1);
    const float u = column_weight_[x];
    out[x] = (1.0f - u) * at_column[i0] + u * at_column[i1];
  }
}

CombinedRows::CombinedRows(const BackgroundMap& map, float level_weight, float noise_weight)
    : map_(map), level_weight_(level_weight), noise_weight_(noise_weight),
      current_(map.width_), step_(map.width_) {}

void CombinedRows::StartInterval(int y) {
  int j0, j1, start, end;
  map_.RowInterval(y, &j0, &j1, &start, &end);
  map_.Row(y, level_weight_, noise_weight_, current_.data());
  if (j1 != j0 && end > y) {
    map_.Row(end, level_weight_, noise_weight_, step_.data());
    const float inverse = 1.0f / static_cast<float>(end - y);
    for (size_t x = 0; x < step_.size(); ++x) step_[x] = (step_[x] - current_[x]) * inverse;
  } else {
    std::fill(step_.begin(), step_.end(), 0.0f);
  }
  interval_end_ = end;
  current_y_ = y;
}

namespace {
STARCAL_TARGET_CLONES("avx2", "default") void AddInPlace(float* a, const float* b, size_t n) {
  for (size_t i = 0; i < n; ++i) a[i] += b[i];
}
}  // namespace

const float* CombinedRows::Row(int y) {
  if (current_y_ < 0 || y > interval_end_ || y < current_y_) {
    StartInterval(y);
    return current_.data();
  }
  for (; current_y_ < y; ++current_y_) {
    AddInPlace(current_.data(), step_.data(), current_.size());
  }
  return current_.data();
}

}  // namespace starcal::detect
