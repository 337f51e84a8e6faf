#include "starcal/detect/segment.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "starcal/core/error.h"
#include "starcal/detect/internal/target_clones.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define STARCAL_HAVE_X86 1
#endif

namespace starcal::detect {
namespace {

struct Run {
  int y, x0, x1;  // inclusive
  int parent;
  float peak_excess;
  int peak_x;
};

int Find(std::vector<Run>& runs, int i) {
  while (runs[i].parent != i) {
    runs[i].parent = runs[runs[i].parent].parent;
    i = runs[i].parent;
  }
  return i;
}

void Unite(std::vector<Run>& runs, int a, int b) {
  a = Find(runs, a);
  b = Find(runs, b);
  if (a != b) runs[std::max(a, b)].parent = std::min(a, b);
}

// Pixels of a row are tested in blocks of 32 columns; bit (x % 32) of word x / 32 of a row's
// mask is set where the box sum at x exceeds the threshold.
constexpr int kBlock = 32;

// Runs of set bits of one row's mask, appended to `runs` with the box-sum excess at each pixel
// (box_sum(x) - threshold[x]) giving the run's peak. `active` lists, in increasing order, the
// words that may be nonzero; all others must be zero.
template <typename BoxSum>
void AppendRuns(const uint32_t* mask, const std::vector<int>& active, int width, int y, const float* threshold,
                BoxSum box_sum, std::vector<Run>* runs) {
  int x = 0;  // columns before x are done
  for (const int word : active) {
    const int word_begin = word * kBlock;
    if (x >= word_begin + kBlock) continue;  // taken by a run from an earlier word
    uint32_t bits = mask[word] & (x > word_begin ? ~0u << (x - word_begin) : ~0u);
    while (bits != 0) {
      x = word_begin + __builtin_ctz(bits);
      Run run{y, x, x, static_cast<int>(runs->size()), static_cast<float>(box_sum(x)) - threshold[x], x};
      // Extend while the next bit is set (possibly into the next words).
      while (x + 1 < width && (mask[(x + 1) / kBlock] >> ((x + 1) % kBlock)) & 1u) {
        ++x;
        const float excess = static_cast<float>(box_sum(x)) - threshold[x];
        if (excess > run.peak_excess) {
          run.peak_excess = excess;
          run.peak_x = x;
        }
      }
      run.x1 = x;
      runs->push_back(run);
      x += 2;  // x + 1 is clear
      if (x >= word_begin + kBlock) break;
      bits = mask[word] & (~0u << (x - word_begin));
    }
  }
}

// 8-connectivity of the runs [row_begin, end) with those of the previous row
// [previous_begin, previous_end): overlap of [x0 - 1, x1 + 1].
void JoinRows(std::vector<Run>* runs, int previous_begin, int previous_end, int row_begin) {
  std::vector<Run>& r = *runs;
  int p = previous_begin;
  for (int k = row_begin; k < static_cast<int>(r.size()); ++k) {
    while (p < previous_end && r[p].x1 < r[k].x0 - 1) ++p;
    for (int q = p; q < previous_end && r[q].x0 <= r[k].x1 + 1; ++q) Unite(r, q, k);
  }
}

// ---- 16-bit images -----------------------------------------------------------------------

// Exact 3x3 box sum of a 16-bit image at column x of the row b (rows a above, c below).
inline int BoxSumU16(const uint16_t* a, const uint16_t* b, const uint16_t* c, int x) {
  return a[x - 1] + a[x] + a[x + 1] + b[x - 1] + b[x] + b[x + 1] + c[x - 1] + c[x] + c[x + 1];
}

// Exact test of the columns of block `word` (border columns 0 and W-1 never set).
uint32_t ExactBlockU16(const uint16_t* a, const uint16_t* b, const uint16_t* c, const float* threshold, int width,
                       int word) {
  const int x_begin = std::max(1, word * kBlock), x_end = std::min(width - 1, (word + 1) * kBlock);
  uint32_t bits = 0;
  for (int x = x_begin; x < x_end; ++x) {
    // Sums below 2^24 are exact in float, so this is the float comparison of the box sum.
    if (static_cast<float>(BoxSumU16(a, b, c, x)) > threshold[x]) bits |= 1u << (x - word * kBlock);
  }
  return bits;
}

// Blocks that may hold a pixel above threshold: the box sum (saturated at 65535) exceeds the
// block's lower bound of the threshold, `bound[word]` (in [0, 65534], so the test is never
// false where the exact one is true). Sets bit `word` of `candidates` (one bit per block).
// Baseline version, one pixel at a time.
void CandidateBlocksScalar(const uint16_t* a, const uint16_t* b, const uint16_t* c, const uint16_t* bound, int width,
                           uint64_t* candidates) {
  const int words = (width + kBlock - 1) / kBlock;
  for (int word = 0; word < words; ++word) {
    const int x_begin = std::max(1, word * kBlock), x_end = std::min(width - 1, (word + 1) * kBlock);
    for (int x = x_begin; x < x_end; ++x) {
      if (std::min(BoxSumU16(a, b, c, x), 65535) > bound[word]) {
        candidates[word / 64] |= uint64_t{1} << (word % 64);
        break;
      }
    }
  }
}

#ifdef STARCAL_HAVE_X86
// Vector versions: vertical sums of the three rows in saturated 16-bit lanes, then per block the
// horizontal 3-sum from unaligned loads of the vertical sums, compared with the block's bound.
// `vertical` has zeros at [-1] and [width, 32 * blocks + 1) (columns outside the image only
// lower the sums of the border columns, which are never set anyway); `next` is the row read
// after c (prefetched).
__attribute__((target("avx2"))) void CandidateBlocksAvx2(const uint16_t* a, const uint16_t* b, const uint16_t* c,
                                                         const uint16_t* next, const uint16_t* bound, int width,
                                                         uint16_t* vertical, uint64_t* candidates) {
  int x = 0;
  for (; x + 16 <= width; x += 16) {
    if ((x & 31) == 0) _mm_prefetch(reinterpret_cast<const char*>(next + x), _MM_HINT_T0);
    const __m256i va = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + x));
    const __m256i vb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + x));
    const __m256i vc = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(c + x));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(vertical + x), _mm256_adds_epu16(_mm256_adds_epu16(va, vb), vc));
  }
  for (; x < width; ++x) vertical[x] = static_cast<uint16_t>(std::min(a[x] + b[x] + c[x], 65535));
  const int words = (width + kBlock - 1) / kBlock;
  for (int word = 0; word < words; ++word) {
    const __m256i limit = _mm256_set1_epi16(static_cast<short>(bound[word]));
    __m256i any = _mm256_setzero_si256();
    for (int h = 0; h < kBlock; h += 16) {
      const uint16_t* v = vertical + word * kBlock + h;
      const __m256i left = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v - 1));
      const __m256i centre = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v));
      const __m256i right = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(v + 1));
      const __m256i sum = _mm256_adds_epu16(_mm256_adds_epu16(left, centre), right);
      any = _mm256_or_si256(any, _mm256_subs_epu16(sum, limit));  // nonzero where sum > bound
    }
    if (!_mm256_testz_si256(any, any)) candidates[word / 64] |= uint64_t{1} << (word % 64);
  }
}

// Vertical sums (saturated) of the 32 columns from x, zero past the row's end (masked loads).
__attribute__((target("avx512bw"))) inline __m512i VerticalSums512(const uint16_t* a, const uint16_t* b,
                                                                   const uint16_t* c, int x, int width) {
  if (x >= width) return _mm512_setzero_si512();
  if (x + kBlock <= width) {
    return _mm512_adds_epu16(_mm512_adds_epu16(_mm512_loadu_si512(a + x), _mm512_loadu_si512(b + x)),
                             _mm512_loadu_si512(c + x));
  }
  const __mmask32 inside = (1u << (width - x)) - 1u;
  return _mm512_adds_epu16(
      _mm512_adds_epu16(_mm512_maskz_loadu_epi16(inside, a + x), _mm512_maskz_loadu_epi16(inside, b + x)),
      _mm512_maskz_loadu_epi16(inside, c + x));
}

// The same with 32 lanes, one block per vector, without the vertical buffer: the vertical sums
// of the previous, current and next block stay in registers, and the columns x - 1 and x + 1
// come from them by cross-lane permutes. A partial last block is read with masked loads (lanes
// past the row are zero, as the padding of the AVX2 version).
__attribute__((target("avx512bw"))) void CandidateBlocksAvx512(const uint16_t* a, const uint16_t* b, const uint16_t* c,
                                                               const uint16_t* next, const uint16_t* bound, int width,
                                                               uint64_t* candidates) {
  const int words = (width + kBlock - 1) / kBlock;
  // Lane i of permutex2var(p, index, q) is lane index[i] of the 64 lanes (p, q).
  alignas(64) static const uint16_t kLeft[32] = {31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46,
                                                 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62};
  alignas(64) static const uint16_t kRight[32] = {1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16,
                                                  17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32};
  const __m512i left_index = _mm512_load_si512(kLeft), right_index = _mm512_load_si512(kRight);
  __m512i previous = _mm512_setzero_si512(), current = VerticalSums512(a, b, c, 0, width);
  for (int word = 0; word < words; ++word) {
    _mm_prefetch(reinterpret_cast<const char*>(next + word * kBlock), _MM_HINT_T0);
    const __m512i following = VerticalSums512(a, b, c, (word + 1) * kBlock, width);
    const __m512i left = _mm512_permutex2var_epi16(previous, left_index, current);     // columns x - 1
    const __m512i right = _mm512_permutex2var_epi16(current, right_index, following);  // columns x + 1
    const __m512i sum = _mm512_adds_epu16(_mm512_adds_epu16(left, current), right);
    if (_mm512_cmpgt_epu16_mask(sum, _mm512_set1_epi16(static_cast<short>(bound[word]))) != 0)
      candidates[word / 64] |= uint64_t{1} << (word % 64);
    previous = current;
    current = following;
  }
}
#endif

}  // namespace

bool CpuSupports(Vectorization v) {
#ifdef STARCAL_HAVE_X86
  switch (v) {
    case Vectorization::kAvx512: return __builtin_cpu_supports("avx512bw");
    case Vectorization::kAvx2: return __builtin_cpu_supports("avx2");
    default: return true;
  }
#else
  return v == Vectorization::kAuto || v == Vectorization::kScalar;
#endif
}

namespace {

Vectorization Resolve(Vectorization v) {
  if (v != Vectorization::kAuto) {
    if (!CpuSupports(v)) throw OptionsError("FindComponents: this CPU lacks the requested vector instructions");
    return v;
  }
  if (CpuSupports(Vectorization::kAvx512)) return Vectorization::kAvx512;
  if (CpuSupports(Vectorization::kAvx2)) return Vectorization::kAvx2;
  return Vectorization::kScalar;
}

// The threshold level_weight * level + noise_weight * noise over the rows where the background
// map is linear in y (between two rows of tile centres): its first row and its step per row,
// and per block of 32 columns a lower bound in [0, 65534] over all those rows (the minimum of
// the two end rows, less a margin for float rounding).
class LinearThreshold {
 public:
  LinearThreshold(const BackgroundMap& background, int width, float level_weight, float noise_weight)
      : background_(background), level_weight_(level_weight), noise_weight_(noise_weight), first_(width),
        step_(width), bound_((width + kBlock - 1) / kBlock) {}

  // Makes row y current (rows increase); recomputes the pieces when y leaves the range.
  void Cover(int y) {
    if (y >= first_row_ && y <= last_row_) return;
    background_.LinearRowRange(y, &first_row_, &last_row_);
    const int width = static_cast<int>(first_.size());
    std::vector<float>& last = scratch_;
    last.resize(width);
    background_.Row(first_row_, level_weight_, noise_weight_, first_.data());
    background_.Row(last_row_, level_weight_, noise_weight_, last.data());
    const float inverse_rows = last_row_ > first_row_ ? 1.0f / static_cast<float>(last_row_ - first_row_) : 0.0f;
    for (int x = 0; x < width; ++x) step_[x] = (last[x] - first_[x]) * inverse_rows;
    for (size_t word = 0; word < bound_.size(); ++word) {
      float lowest = 1e30f;
      for (int x = static_cast<int>(word) * kBlock; x < std::min(width, static_cast<int>(word + 1) * kBlock); ++x)
        lowest = std::min({lowest, first_[x], last[x]});
      const double with_margin = std::floor(static_cast<double>(lowest) - 1.0 - 1e-4 * std::fabs(lowest));
      // NaN (never expected) gives 0, which only makes every block a candidate.
      bound_[word] = static_cast<uint16_t>(with_margin > 0 ? std::min(with_margin, 65534.0) : 0.0);
    }
  }
  // Threshold of row y (covered) at the columns of block `word`, written to out[x].
  void Block(int y, int word, float* out) const {
    const float rows = static_cast<float>(y - first_row_);
    const int width = static_cast<int>(first_.size());
    for (int x = word * kBlock; x < std::min(width, (word + 1) * kBlock); ++x) out[x] = first_[x] + rows * step_[x];
  }
  const uint16_t* bounds() const { return bound_.data(); }

 private:
  const BackgroundMap& background_;
  float level_weight_, noise_weight_;
  int first_row_ = -1, last_row_ = -2;
  std::vector<float> first_, step_, scratch_;
  std::vector<uint16_t> bound_;
};

std::vector<Run> ThresholdRunsU16(const image::Image& image, const BackgroundMap& background, double threshold_sigma,
                                  Vectorization vectorization) {
  const int width = image.width_px(), height = image.height_px();
  LinearThreshold thresholds(background, width, 9.0f, static_cast<float>(3.0 * threshold_sigma));
  const int words = (width + kBlock - 1) / kBlock;
  std::vector<uint64_t> candidates((words + 63) / 64);
  std::vector<uint32_t> mask(words, 0u);  // zero outside the active words of the current row
  std::vector<int> active;
  // Vertical sums at [kPad, kPad + width) with zeros around (see CandidateBlocksAvx2).
  constexpr int kPad = 32;
  std::vector<uint16_t> vertical_storage(vectorization == Vectorization::kAvx2 ? kPad + words * kBlock + kPad : 0, 0);
  uint16_t* vertical = vertical_storage.empty() ? nullptr : vertical_storage.data() + kPad;
  std::vector<float> threshold(width);  // valid in the candidate blocks of the current row
  std::vector<Run> runs;
  runs.reserve(2 * static_cast<size_t>(height));  // one allocation for a typical star field, not ~12 doublings
  int previous_begin = 0, previous_end = 0;  // runs of row y - 1
  for (int y = 1; y + 1 < height; ++y) {
    thresholds.Cover(y);
    const uint16_t* bound = thresholds.bounds();
    const uint16_t *a = image.u16_row(y - 1), *b = image.u16_row(y), *c = image.u16_row(y + 1);
    std::fill(candidates.begin(), candidates.end(), 0);
#ifdef STARCAL_HAVE_X86
    const uint16_t* next = y + 2 < height ? image.u16_row(y + 2) : c;
    if (vectorization == Vectorization::kAvx512) {
      CandidateBlocksAvx512(a, b, c, next, bound, width, candidates.data());
    } else if (vectorization == Vectorization::kAvx2) {
      CandidateBlocksAvx2(a, b, c, next, bound, width, vertical, candidates.data());
    } else {
      CandidateBlocksScalar(a, b, c, bound, width, candidates.data());
    }
#else
    (void)vertical;
    CandidateBlocksScalar(a, b, c, bound, width, candidates.data());
#endif
    const int row_begin = static_cast<int>(runs.size());
    active.clear();
    for (size_t k = 0; k < candidates.size(); ++k) {
      for (uint64_t bits = candidates[k]; bits != 0; bits &= bits - 1) {
        const int word = static_cast<int>(k * 64) + __builtin_ctzll(bits);
        thresholds.Block(y, word, threshold.data());
        mask[word] = ExactBlockU16(a, b, c, threshold.data(), width, word);
        if (mask[word] != 0) active.push_back(word);
      }
    }
    if (!active.empty()) {
      AppendRuns(mask.data(), active, width, y, threshold.data(), [a, b, c](int x) { return BoxSumU16(a, b, c, x); },
                 &runs);
      for (const int word : active) mask[word] = 0;  // all zero again for the next row
    }
    JoinRows(&runs, previous_begin, previous_end, row_begin);
    previous_begin = row_begin;
    previous_end = static_cast<int>(runs.size());
  }
  return runs;
}

// ---- float images ------------------------------------------------------------------------

// Vertical 3-row sums (every column) of three float rows.
STARCAL_TARGET_CLONES("avx2", "default") void VerticalSum(const float* a, const float* b, const float* c,
                                                                    int width, float* vertical) {
  for (int x = 0; x < width; ++x) vertical[x] = a[x] + b[x] + c[x];
}

std::vector<Run> ThresholdRunsF32(const image::Image& image, const BackgroundMap& background, double threshold_sigma) {
  const int width = image.width_px(), height = image.height_px();
  std::vector<float> vertical(width);
  const int words = (width + kBlock - 1) / kBlock;
  std::vector<uint32_t> mask(words);
  std::vector<int> active;
  CombinedRows thresholds(background, 9.0f, static_cast<float>(3.0 * threshold_sigma));
  std::vector<Run> runs;
  int previous_begin = 0, previous_end = 0;
  for (int y = 1; y + 1 < height; ++y) {
    VerticalSum(image.f32_row(y - 1), image.f32_row(y), image.f32_row(y + 1), width, vertical.data());
    const float* threshold = thresholds.Row(y);
    const float* v = vertical.data();
    auto box_sum = [v](int x) { return v[x - 1] + v[x] + v[x + 1]; };
    std::fill(mask.begin(), mask.end(), 0u);
    for (int x = 1; x + 1 < width; ++x) {
      if (box_sum(x) > threshold[x]) mask[x / kBlock] |= 1u << (x % kBlock);
    }
    active.clear();
    for (int word = 0; word < words; ++word)
      if (mask[word] != 0) active.push_back(word);
    const int row_begin = static_cast<int>(runs.size());
    AppendRuns(mask.data(), active, width, y, threshold, box_sum, &runs);
    JoinRows(&runs, previous_begin, previous_end, row_begin);
    previous_begin = row_begin;
    previous_end = static_cast<int>(runs.size());
  }
  return runs;
}

}  // namespace

std::vector<Component> FindComponents(const image::Image& image, const BackgroundMap& background, double threshold_sigma,
                                      Vectorization vectorization) {
  const Vectorization resolved = Resolve(vectorization);
  std::vector<Component> components;
  if (image.width_px() < 3 || image.height_px() < 3) return components;
  std::vector<Run> runs = image.is_integer() ? ThresholdRunsU16(image, background, threshold_sigma, resolved)
                                             : ThresholdRunsF32(image, background, threshold_sigma);
  std::vector<int> index_of_root(runs.size(), -1);
  int roots = 0;
  for (int i = 0; i < static_cast<int>(runs.size()); ++i) roots += Find(runs, i) == i;
  components.reserve(roots);  // one allocation (fresh pages are expensive to touch in some VMs)
  for (int i = 0; i < static_cast<int>(runs.size()); ++i) {
    const int root = Find(runs, i);
    if (index_of_root[root] < 0) {
      index_of_root[root] = static_cast<int>(components.size());
      Component c;
      c.x_min = runs[i].x0;
      c.x_max = runs[i].x1;
      c.y_min = c.y_max = runs[i].y;
      c.peak_excess = -1e30f;
      components.push_back(c);
    }
    Component& c = components[index_of_root[root]];
    const Run& run = runs[i];
    c.x_min = std::min(c.x_min, run.x0);
    c.x_max = std::max(c.x_max, run.x1);
    c.y_min = std::min(c.y_min, run.y);
    c.y_max = std::max(c.y_max, run.y);
    c.pixel_count += run.x1 - run.x0 + 1;
    if (run.peak_excess > c.peak_excess) {
      c.peak_excess = run.peak_excess;
      c.peak_x = run.peak_x;
      c.peak_y = run.y;
    }
  }
  return components;
}

}  // namespace starcal::detect
