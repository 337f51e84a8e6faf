// Field fill K_f and frame selection against brute force and analytic expectations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>

#include "starcal/analysis/field_fill.h"
#include "starcal/core/error.h"

namespace starcal::analysis {
namespace {

const camera::SensorGeometry kOgvt{5120, 3840, 6.4};

TEST(FieldFill, CellsOfKnownPixels) {
  FillGrid g;  // 20 x 20: cells of 256 x 192 px
  EXPECT_EQ(CellOfPixel(kOgvt, g, {0, 0}), 0);
  EXPECT_EQ(CellOfPixel(kOgvt, g, {255.4, 191.4}), 0);
  EXPECT_EQ(CellOfPixel(kOgvt, g, {255.6, 0}), 1);
  EXPECT_EQ(CellOfPixel(kOgvt, g, {0, 191.6}), 20);
  EXPECT_EQ(CellOfPixel(kOgvt, g, {5119, 3839}), 399);
  EXPECT_EQ(CellOfPixel(kOgvt, g, {-0.6, 10}), -1);
  EXPECT_EQ(CellOfPixel(kOgvt, g, {10, 3839.6}), -1);
  const auto cells = CellsOfPoints(kOgvt, g, {{1, 1}, {2, 2}, {300, 1}, {5000, 3800}});
  ASSERT_EQ(cells.size(), 3u);
  EXPECT_DOUBLE_EQ(FieldFill(cells, g), 3.0 / 400.0);
}

TEST(FieldFill, RandomFrameOf300StarsMatchesPoissonExpectation) {
  // 300 uniform stars in 400 cells fill 1 - (1 - 1/400)^300 = 0.528 of them on average.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(-0.5, 5119.5), uy(-0.5, 3839.5);
  double mean = 0;
  const int trials = 50;
  for (int t = 0; t < trials; ++t) {
    std::vector<Eigen::Vector2d> p;
    for (int i = 0; i < 300; ++i) p.emplace_back(ux(rng), uy(rng));
    mean += FieldFill(CellsOfPoints(kOgvt, FillGrid{}, p), FillGrid{}) / trials;
  }
  EXPECT_NEAR(mean, 1 - std::pow(1 - 1.0 / 400, 300), 0.005);
}

// Minimum subset size by enumeration of all subsets.
int BruteForceMinimum(const std::vector<std::vector<int>>& cells, const std::vector<int>& points, int needed_cells,
                      int needed_points) {
  const int n = static_cast<int>(cells.size());
  int best = 1000;
  for (int mask = 1; mask < (1 << n); ++mask) {
    const int k = __builtin_popcount(mask);
    if (k >= best) continue;
    std::vector<char> cov(400, 0);
    int c = 0, p = 0;
    for (int i = 0; i < n; ++i)
      if (mask >> i & 1) {
        p += points[i];
        for (int x : cells[i]) c += !cov[x]++;
      }
    if (c >= needed_cells && p >= needed_points) best = k;
  }
  return best;
}

// The exact search as it was before the bitset cover (commit ac52eb7), kept as the reference:
// on every case where it completes, the new search must select the same frames.
struct OldSearch {
  const std::vector<std::vector<int>>* cells;
  const std::vector<int>* points;
  std::vector<int> order;        // frames by decreasing cell count
  int needed_cells = 0, needed_points = 0, max_frames = 0;
  long long nodes = 0, node_limit = 0;
  bool aborted = false;
  std::vector<int> cover;        // cover count per cell
  std::vector<int> chosen, best;

  // Depth-first: choose frames from order[start..] while the subset has < max_frames frames.
  bool Dfs(size_t start, int covered, int pts) {
    if (covered >= needed_cells && pts >= needed_points) {
      best = chosen;
      return true;
    }
    if (static_cast<int>(chosen.size()) >= max_frames) return false;
    if (++nodes > node_limit) {
      aborted = true;
      return false;
    }
    const int slots = max_frames - static_cast<int>(chosen.size());
    // Bound: the `slots` largest remaining cell counts and point counts (order is by cells).
    int cell_bound = covered, point_bound = pts;
    std::vector<int> rem_points;
    for (size_t k = start; k < order.size(); ++k) rem_points.push_back((*points)[order[k]]);
    for (int s = 0; s < slots && start + s < order.size(); ++s) cell_bound += (*cells)[order[start + s]].size();
    std::partial_sort(rem_points.begin(), rem_points.begin() + std::min<size_t>(slots, rem_points.size()),
                      rem_points.end(), std::greater<int>());
    for (int s = 0; s < slots && s < static_cast<int>(rem_points.size()); ++s) point_bound += rem_points[s];
    if (cell_bound < needed_cells || point_bound < needed_points) return false;
    for (size_t k = start; k < order.size(); ++k) {
      const int f = order[k];
      int gain = 0;
      for (int c : (*cells)[f]) gain += cover[c]++ == 0;
      chosen.push_back(f);
      const bool ok = Dfs(k + 1, covered + gain, pts + (*points)[f]);
      chosen.pop_back();
      for (int c : (*cells)[f]) --cover[c];
      if (ok || aborted) return ok;
      // Prune: the remaining frames have no more cells than this one, so the bound above is
      // rechecked at the next level.
    }
    return false;
  }
};


struct OldOutcome {
  std::vector<int> frames;  // ascending
  bool proven = true;
};

OldOutcome OldSelectFrames(const std::vector<std::vector<int>>& cells, const std::vector<int>& points,
                           std::vector<int> greedy, int needed, int min_points, long long node_limit) {
  OldSearch s;
  s.cells = &cells;
  s.points = &points;
  s.order.resize(cells.size());
  std::iota(s.order.begin(), s.order.end(), 0);
  std::stable_sort(s.order.begin(), s.order.end(), [&](int a, int b) { return cells[a].size() > cells[b].size(); });
  s.needed_cells = needed;
  s.needed_points = min_points;
  s.node_limit = node_limit;
  s.cover.assign(400, 0);
  OldOutcome out;
  out.frames = greedy;
  for (int k = static_cast<int>(greedy.size()) - 1; k >= 1; --k) {
    s.max_frames = k;
    s.best.clear();
    if (s.Dfs(0, 0, 0)) {
      out.frames = s.best;
      continue;
    }
    out.proven = !s.aborted;
    break;
  }
  std::sort(out.frames.begin(), out.frames.end());
  return out;
}

// Random frames on a 20 x 20 grid: each frame's stars fill a random sub-rectangle of the field
// (a pointing), so frames overlap as in a rotation series.
void RandomPointings(std::mt19937_64* rng, int n, std::vector<std::vector<int>>* cells, std::vector<int>* points) {
  std::uniform_int_distribution<int> extent(8, 16), stars(60, 300);
  cells->assign(n, {});
  points->assign(n, 0);
  for (int i = 0; i < n; ++i) {
    const int w = extent(*rng), h = extent(*rng);
    const int c0 = std::uniform_int_distribution<int>(0, 20 - w)(*rng), r0 = std::uniform_int_distribution<int>(0, 20 - h)(*rng);
    std::uniform_int_distribution<int> col(c0, c0 + w - 1), row(r0, r0 + h - 1);
    (*points)[i] = stars(*rng);
    for (int k = 0; k < (*points)[i]; ++k) (*cells)[i].push_back(row(*rng) * 20 + col(*rng));
    std::sort((*cells)[i].begin(), (*cells)[i].end());
    (*cells)[i].erase(std::unique((*cells)[i].begin(), (*cells)[i].end()), (*cells)[i].end());
  }
}

TEST(FrameSelection, SameSelectionsAsTheOldSearchWhereItCompletes) {
  std::mt19937_64 rng(2026);
  int compared = 0, improved = 0;
  for (int trial = 0; trial < 80; ++trial) {
    std::vector<std::vector<int>> cells;
    std::vector<int> points;
    RandomPointings(&rng, 14 + trial % 9, &cells, &points);
    SelectionOptions o;
    o.target_fill = trial % 2 ? 0.8 : 0.9;
    o.min_points = 400 + 50 * (trial % 5);
    o.search_node_limit = 200000;
    const Selection now = SelectFrames(cells, points, FillGrid{}, o);
    if (!now.reached) continue;
    const int needed = static_cast<int>(std::ceil(o.target_fill * 400 - 1e-9));
    // The greedy pass is unchanged; its frames in the order chosen are needed only for their count.
    const OldOutcome old = OldSelectFrames(cells, points, std::vector<int>(now.greedy_frames, -1), needed,
                                           o.min_points, o.search_node_limit);
    if (!old.proven) continue;
    ++compared;
    EXPECT_TRUE(now.proven_minimal) << trial;
    if (static_cast<int>(old.frames.size()) < now.greedy_frames) {
      ++improved;
      EXPECT_EQ(now.frames, old.frames) << "trial " << trial;
    }
    else EXPECT_EQ(static_cast<int>(now.frames.size()), now.greedy_frames) << "trial " << trial;
  }
  EXPECT_GE(compared, 40);
  EXPECT_GE(improved, 3);  // cases where the search, not the greedy pass, chose the frames
}

TEST(FrameSelection, FewestFramesEqualsBruteForce) {
  std::mt19937_64 rng(11);
  FillGrid g{10, 10};
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 12;
    std::vector<std::vector<int>> cells(n);
    std::vector<int> points(n);
    std::uniform_int_distribution<int> cell(0, 99), size(5, 40);
    for (int i = 0; i < n; ++i) {
      const int m = size(rng);
      for (int k = 0; k < m; ++k) cells[i].push_back(cell(rng));
      std::sort(cells[i].begin(), cells[i].end());
      cells[i].erase(std::unique(cells[i].begin(), cells[i].end()), cells[i].end());
      points[i] = m;
    }
    SelectionOptions o;
    o.target_fill = 0.8;
    o.min_points = 60;
    const int brute = BruteForceMinimum(cells, points, 80, 60);
    const Selection s = SelectFrames(cells, points, g, o);
    if (brute > n) {
      EXPECT_FALSE(s.reached) << trial;
      EXPECT_FALSE(s.reason.empty());
      continue;
    }
    ASSERT_TRUE(s.reached) << trial;
    EXPECT_TRUE(s.proven_minimal) << trial;
    EXPECT_EQ(static_cast<int>(s.frames.size()), brute) << "trial " << trial << " greedy " << s.greedy_frames;
    EXPECT_GE(s.fill, 0.8);
    EXPECT_GE(s.points, 60);
  }
}

TEST(FrameSelection, NodeLimitReportsUnprovenAndInvalidOptionsThrow) {
  std::vector<std::vector<int>> cells;
  std::vector<int> points;
  for (int i = 0; i < 40; ++i) {
    cells.push_back({i % 20, (i * 7) % 20, (i * 3 + 1) % 20});
    std::sort(cells.back().begin(), cells.back().end());
    cells.back().erase(std::unique(cells.back().begin(), cells.back().end()), cells.back().end());
    points.push_back(3);
  }
  SelectionOptions o;
  o.target_fill = 1.0;
  o.min_points = 0;
  o.search_node_limit = 3;
  const Selection s = SelectFrames(cells, points, FillGrid{5, 4}, o);
  ASSERT_TRUE(s.reached);
  EXPECT_FALSE(s.proven_minimal);
  EXPECT_NE(s.reason.find("node limit"), std::string::npos);
  o.target_fill = 1.5;
  EXPECT_THROW(SelectFrames(cells, points, FillGrid{5, 4}, o), OptionsError);
}

}  // namespace
}  // namespace starcal::analysis
