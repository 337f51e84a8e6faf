#pragma once
// The sensor split into equal cells (the paper's 20 x 20 grid of the field fill K_f, the
// report's maps): the one rule of which cell a pixel position falls in. Pixel centres are at
// integers (SPEC section 3), so the sensor spans [-0.5, W - 0.5) x [-0.5, H - 0.5) px and cell
// k of `cells` along an axis of `size_px` pixels covers [-0.5 + k s, -0.5 + (k + 1) s), s = size_px / cells.

namespace starcal::camera {

// Cell number along one axis: floor((px + 0.5) * cells / size_px), not clamped (negative or
// >= cells outside the sensor; INT_MIN for NaN). Callers reject or clamp.
int SensorCellAlongAxis(double px, int size_px, int cells);

// Centre (px) of cell `cell` along one axis: -0.5 + (cell + 0.5) * size_px / cells.
double SensorCellCentrePx(int cell, int size_px, int cells);

}  // namespace starcal::camera
