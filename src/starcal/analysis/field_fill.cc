#include "starcal/analysis/field_fill.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numeric>

#include "starcal/camera/sensor_cells.h"
#include "starcal/core/error.h"

namespace starcal::analysis {

bool FillGrid::IsValid(std::string* error) const {
  if (cols >= 1 && rows >= 1 && cols <= 1000 && rows <= 1000) return true;
  if (error) *error = "fill grid must have 1..1000 cells per side";
  return false;
}

bool SelectionOptions::IsValid(std::string* error) const {
  if (!(target_fill > 0 && target_fill <= 1)) {
    if (error) *error = "target fill must be in (0, 1]";
    return false;
  }
  if (min_points < 0 || search_node_limit < 0) {
    if (error) *error = "minimum points and node limit must be >= 0";
    return false;
  }
  return true;
}

int CellOfPixel(const camera::SensorGeometry& sensor, const FillGrid& grid, const Eigen::Vector2d& px) {
  // Outside the sensor [-0.5, W - 0.5) x [-0.5, H - 0.5): no cell.
  if (!(px.x() >= -0.5 && px.x() < sensor.width_px - 0.5 && px.y() >= -0.5 && px.y() < sensor.height_px - 0.5))
    return -1;
  const int c = std::min(grid.cols - 1, camera::SensorCellAlongAxis(px.x(), sensor.width_px, grid.cols));
  const int r = std::min(grid.rows - 1, camera::SensorCellAlongAxis(px.y(), sensor.height_px, grid.rows));
  return r * grid.cols + c;
}

CellCollector::CellCollector(const camera::SensorGeometry& sensor, const FillGrid& grid)
    : sensor_(sensor), grid_(grid), hit_(static_cast<size_t>(std::max(0, grid.cols * grid.rows)), false) {}

void CellCollector::Add(const Eigen::Vector2d& px) {
  const int c = CellOfPixel(sensor_, grid_, px);
  if (c >= 0 && static_cast<size_t>(c) < hit_.size()) hit_[c] = true;
}

std::vector<int> CellCollector::Cells() const {
  std::vector<int> cells;
  for (size_t c = 0; c < hit_.size(); ++c)
    if (hit_[c]) cells.push_back(static_cast<int>(c));
  return cells;
}

std::vector<int> CellsOfPoints(const camera::SensorGeometry& sensor, const FillGrid& grid,
                               const std::vector<Eigen::Vector2d>& points_px) {
  CellCollector cells(sensor, grid);
  for (const auto& p : points_px) cells.Add(p);
  return cells.Cells();
}

double FieldFill(const std::vector<int>& cells, const FillGrid& grid) {
  std::vector<int> c = cells;
  std::sort(c.begin(), c.end());
  c.erase(std::unique(c.begin(), c.end()), c.end());
  return static_cast<double>(c.size()) / (static_cast<double>(grid.cols) * grid.rows);
}

namespace {

// Cells as a bitset of 64-bit words (400 cells = 7 words at the default grid).
using CellBits = std::vector<uint64_t>;

CellBits BitsOfCells(const std::vector<int>& cells, int n_cells) {
  CellBits b((n_cells + 63) / 64, 0);
  for (int c : cells)
    if (c >= 0 && c < n_cells) b[c >> 6] |= uint64_t{1} << (c & 63);
  return b;
}

// Number of cells of `frame` not in `cover`.
int NewCells(const CellBits& frame, const CellBits& cover) {
  int n = 0;
  for (size_t w = 0; w < frame.size(); ++w) n += __builtin_popcountll(frame[w] & ~cover[w]);
  return n;
}

// gains[k - start] = NewCells(bits[k], cover) for every k >= start. Cloned for POPCNT (chosen at
// load time): without it __builtin_popcountll is a library call, 14 % of a 720-frame `run`.
__attribute__((target_clones("popcnt", "default"))) void NewCellsOfEach(const std::vector<CellBits>& bits,
                                                                     size_t start, const CellBits& cover,
                                                                     std::vector<int>* gains) {
  gains->resize(bits.size() - start);
  for (size_t k = start; k < bits.size(); ++k) {
    int n = 0;
    for (size_t w = 0; w < cover.size(); ++w) n += __builtin_popcountll(bits[k][w] & ~cover[w]);
    (*gains)[k - start] = n;
  }
}

// Sums of the `slots` largest values over every suffix: out[k] = sum of the `slots` largest of
// values[k..]. Scanned from the end with a min-heap of the current best `slots` (`heap`: scratch).
void SuffixTopSums(const std::vector<int>& values, int slots, std::vector<int>* out, std::vector<int>* heap_scratch) {
  out->assign(values.size() + 1, 0);
  std::vector<int>& heap = *heap_scratch;
  heap.clear();
  int sum = 0;
  for (size_t k = values.size(); k-- > 0;) {
    const int v = values[k];
    if (static_cast<int>(heap.size()) < slots) {
      heap.push_back(v);
      std::push_heap(heap.begin(), heap.end(), std::greater<int>());
      sum += v;
    } else if (slots > 0 && v > heap.front()) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<int>());
      sum += v - heap.back();
      heap.back() = v;
      std::push_heap(heap.begin(), heap.end(), std::greater<int>());
    }
    (*out)[k] = sum;
  }
}

// Branch and bound over subsets of frames in a fixed order (by decreasing cell count). The
// visiting order is that of a plain depth-first enumeration, so the first subset found at each
// size is the same whatever the bound prunes; the bound only skips subtrees without a solution.
// Bound at a node with `slots` frames left to choose from order[k..]:
//   cells:  covered + min(sum of the `slots` largest new-cell counts |F_f \ C| over order[k..],
//                         |(F_order[k] u ... u F_order[n-1]) \ C|)
//   points: pts + sum of the `slots` largest point counts over order[k..]
// Both only decrease as k grows, so the loop over candidates stops at the first k that fails.
struct Search {
  const std::vector<int>* points;
  std::vector<int> order;              // frames by decreasing cell count
  std::vector<CellBits> bits;          // cells of order[k]
  std::vector<CellBits> suffix_union;  // union of bits[k..]
  int needed_cells = 0, needed_points = 0, max_frames = 0;
  long long nodes = 0, node_limit = 0;  // every evaluated node counts, leaves included
  bool aborted = false;
  CellBits cover;
  std::vector<int> chosen, best;
  // Scratch per depth, sized to max_frames before the search (no allocation per node).
  struct Scratch {
    std::vector<int> gains, pts_left, gain_bound, point_bound, heap;
    CellBits saved_cover;
  };
  std::vector<Scratch> scratch;

  // Depth-first: choose frames from order[start..] while the subset has < max_frames frames.
  bool Dfs(size_t start, int covered, int pts) {
    if (++nodes > node_limit) {
      aborted = true;
      return false;
    }
    if (covered >= needed_cells && pts >= needed_points) {
      best = chosen;
      return true;
    }
    const int slots = max_frames - static_cast<int>(chosen.size());
    if (slots <= 0 || start >= order.size()) return false;
    const size_t n = order.size(), depth = chosen.size();
    Scratch& sc = scratch[depth];
    std::vector<int>& gains = sc.gains;
    NewCellsOfEach(bits, start, cover, &gains);
    sc.pts_left.resize(n - start);
    for (size_t k = start; k < n; ++k) sc.pts_left[k - start] = (*points)[order[k]];
    SuffixTopSums(gains, slots, &sc.gain_bound, &sc.heap);
    SuffixTopSums(sc.pts_left, slots, &sc.point_bound, &sc.heap);
    const std::vector<int>& gain_bound = sc.gain_bound;
    const std::vector<int>& point_bound = sc.point_bound;
    for (size_t k = start; k < n; ++k) {
      const size_t i = k - start;
      const int cell_bound = covered + std::min(gain_bound[i], NewCells(suffix_union[k], cover));
      if (cell_bound < needed_cells || pts + point_bound[i] < needed_points) break;
      sc.saved_cover = cover;
      for (size_t w = 0; w < cover.size(); ++w) cover[w] |= bits[k][w];
      chosen.push_back(order[k]);
      const bool ok = Dfs(k + 1, covered + gains[i], pts + (*points)[order[k]]);
      chosen.pop_back();
      cover = sc.saved_cover;
      if (ok || aborted) return ok;
    }
    return false;
  }
};

}  // namespace

Selection SelectFrames(const std::vector<std::vector<int>>& frame_cells,
                       const std::vector<int>& frame_points, const FillGrid& grid,
                       const SelectionOptions& options) {
  std::string why;
  if (!grid.IsValid(&why) || !options.IsValid(&why)) throw OptionsError("frame selection: " + why);
  if (frame_cells.size() != frame_points.size()) throw OptionsError("frame selection: cells and points differ in size");
  const int n_cells = grid.cols * grid.rows;
  const int needed = static_cast<int>(std::ceil(options.target_fill * n_cells - 1e-9));
  Selection sel;
  // Greedy: most new cells, then most points.
  std::vector<char> in(frame_cells.size(), 0), covered(n_cells, 0);
  int n_covered = 0, pts = 0;
  while (n_covered < needed || pts < options.min_points) {
    int best = -1, best_gain = -1, best_pts = -1;
    for (size_t i = 0; i < frame_cells.size(); ++i) {
      if (in[i]) continue;
      int gain = 0;
      for (int c : frame_cells[i]) gain += c >= 0 && c < n_cells && !covered[c];
      if (n_covered >= needed) gain = 0;  // only points matter now
      if (gain > best_gain || (gain == best_gain && frame_points[i] > best_pts)) {
        best = static_cast<int>(i);
        best_gain = gain;
        best_pts = frame_points[i];
      }
    }
    if (best < 0 || (best_gain == 0 && n_covered < needed)) break;
    in[best] = 1;
    for (int c : frame_cells[best])
      if (c >= 0 && c < n_cells && !covered[c]) covered[c] = 1, ++n_covered;
    pts += frame_points[best];
    sel.frames.push_back(best);
  }
  sel.greedy_frames = static_cast<int>(sel.frames.size());
  sel.reached = n_covered >= needed && pts >= options.min_points;
  if (!sel.reached) {
    sel.reason = "all frames together reach K_f " + std::to_string(double(n_covered) / n_cells) + " and " +
                 std::to_string(pts) + " points, below the target";
    sel.fill = double(n_covered) / n_cells;
    sel.points = pts;
    std::sort(sel.frames.begin(), sel.frames.end());
    return sel;
  }
  // Exact search for fewer frames: iterative deepening below the greedy count.
  Search s;
  s.points = &frame_points;
  s.order.resize(frame_cells.size());
  std::iota(s.order.begin(), s.order.end(), 0);
  std::stable_sort(s.order.begin(), s.order.end(),
                   [&](int a, int b) { return frame_cells[a].size() > frame_cells[b].size(); });
  for (int f : s.order) s.bits.push_back(BitsOfCells(frame_cells[f], n_cells));
  s.suffix_union.assign(s.order.size() + 1, CellBits((n_cells + 63) / 64, 0));
  for (size_t k = s.order.size(); k-- > 0;)
    for (size_t w = 0; w < s.bits[k].size(); ++w) s.suffix_union[k][w] = s.suffix_union[k + 1][w] | s.bits[k][w];
  s.needed_cells = needed;
  s.needed_points = options.min_points;
  s.node_limit = options.search_node_limit;
  s.cover.assign((n_cells + 63) / 64, 0);
  s.scratch.resize(sel.greedy_frames + 1);
  std::vector<int> best = sel.frames;
  bool proven = true;
  for (int k = sel.greedy_frames - 1; k >= 1; --k) {
    s.max_frames = k;
    s.best.clear();
    const bool found = s.Dfs(0, 0, 0);
    if (found) {
      best = s.best;
      continue;  // try fewer still
    }
    if (s.aborted) {
      proven = false;
      sel.reason = "exact search stopped at the node limit";
    }
    break;
  }
  sel.search_nodes = s.nodes;
  sel.proven_minimal = proven;
  sel.frames = best;
  std::sort(sel.frames.begin(), sel.frames.end());
  std::vector<int> all;
  sel.points = 0;
  for (int f : sel.frames) {
    all.insert(all.end(), frame_cells[f].begin(), frame_cells[f].end());
    sel.points += frame_points[f];
  }
  sel.fill = FieldFill(all, grid);
  return sel;
}

}  // namespace starcal::analysis
