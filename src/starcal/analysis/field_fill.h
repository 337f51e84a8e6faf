#pragma once
// Field fill coefficient K_f = N_s / N_f (Smetanin et al. 2017, eq. 2): the sensor split into a
// grid of cells (default 20 x 20), N_s the cells holding at least one identified star over the
// frames considered, N_f the number of cells. Per frame, cumulatively over a series, and the
// selection of the fewest frames that reach a target K_f and a minimum number of points.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "starcal/camera/sensor_geometry.h"

namespace starcal::analysis {

// Grid of cells over the sensor (pixel coordinates).
struct FillGrid {
  int cols = 20, rows = 20;  // cells across and down
  bool IsValid(std::string* error) const;
};

// Cell index (row * cols + col) of a pixel position, or -1 when outside the sensor.
int CellOfPixel(const camera::SensorGeometry& sensor, const FillGrid& grid, const Eigen::Vector2d& px);

// The distinct cells hit by points added one at a time (a series' millions of stars without
// collecting their positions first). Keeps a reference to `sensor`.
class CellCollector {
 public:
  CellCollector(const camera::SensorGeometry& sensor, const FillGrid& grid);
  void Add(const Eigen::Vector2d& px);
  // The cells hit, ascending.
  std::vector<int> Cells() const;

 private:
  const camera::SensorGeometry& sensor_;
  FillGrid grid_;
  std::vector<bool> hit_;
};

// Sorted distinct cells touched by the points (px) of one frame.
std::vector<int> CellsOfPoints(const camera::SensorGeometry& sensor, const FillGrid& grid,
                               const std::vector<Eigen::Vector2d>& points_px);

// K_f of a set of cells: distinct cells / (cols * rows).
double FieldFill(const std::vector<int>& cells, const FillGrid& grid);

// Options of SelectFrames.
struct SelectionOptions {
  double target_fill = 0.99;     // K_f to reach
  int min_points = 400;          // identified stars over the selected frames, at least
  long long search_node_limit = 500000;  // branch-and-bound nodes before giving up on proof
                                         // (then the greedy selection; the CLI's default)
  bool IsValid(std::string* error) const;
};

// Outcome of SelectFrames.
struct Selection {
  bool reached = false;          // the target is reached by some subset
  std::vector<int> frames;       // selected frame indices (ascending), fewest found
  double fill = 0;               // K_f of the selection
  int points = 0;                // points of the selection
  int greedy_frames = 0;         // frames the greedy pass needed
  bool proven_minimal = false;   // the exact search proved no smaller subset reaches the target
  long long search_nodes = 0;    // nodes the exact search visited
  std::string reason;            // why not reached / not proven
};

// Fewest frames whose cells reach options.target_fill and points >= options.min_points.
// frame_cells[i]: sorted cells of frame i; frame_points[i]: its number of points. Greedy (most
// new cells first), then an exact branch-and-bound search for a smaller subset, bounded by the
// node limit.
Selection SelectFrames(const std::vector<std::vector<int>>& frame_cells,
                       const std::vector<int>& frame_points, const FillGrid& grid,
                       const SelectionOptions& options);

}  // namespace starcal::analysis
