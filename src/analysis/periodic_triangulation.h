#pragma once
// The result of triangulating one frame of the periodic Lees–Edwards cell: each periodic triangle
// once, its vertices as indices of real grains (0..N-1). Geometry across the boundary is recovered
// with the Lees–Edwards `separation` (kernels/lees_edwards.h): every Delaunay edge of a dense
// packing is far shorter than half the cell.
#include <array>
#include <cstdint>
#include <vector>

namespace shearcell {

struct PeriodicTriangulation {
  /// Vertices of triangle t, counter-clockwise in the unwrapped plane.
  std::vector<std::array<std::int32_t, 3>> triangles;
  /// neighbors[t][k]: the triangle across the edge opposite vertex k of triangle t.
  std::vector<std::array<std::int32_t, 3>> neighbors;
  std::size_t size() const { return triangles.size(); }
};

}  // namespace shearcell
