#pragma once
// Bowyer–Watson insertion shared by the planar (`Delaunay2D`) and periodic (`PeriodicDelaunay`)
// triangulations. Internal to src/analysis.
//
// Triangles live in one flat array of 128-byte records, two cache lines each. The first holds what
// the walk reads: the coordinates of the three vertices (counter-clockwise), and for each edge k
// (opposite vertex k) an edge handle 4 u + m meaning "triangle u, where this edge is opposite u's
// vertex m", so crossing an edge needs no search. The second holds the prepared in-circle test
// (predicates::CircleCoefficients, apex at vertex 2) and the vertex indices. Carrying the
// coordinates saves the walk and the cavity search a dependent load per triangle, which is what
// their time goes to once the triangulation outgrows L1; carrying the circle turns each of the ~9
// in-circle tests of an insertion into ~10 flops, paid for by ~6 new circles per insertion; one
// record instead of parallel arrays saves the address arithmetic of each (measured on the
// benchmark frame: 1369 instead of 1489 instructions per point, and 1-3 % less time, than 64-byte
// records with parallel vertex and circle arrays; those alone gained 1 % in instructions, nothing
// in time).
//
// The convex hull is closed by triangles through one infinite vertex (index kInfinite, stored with
// NaN coordinates so that every filter on it fails and the exact path sees it), so every triangle
// has three neighbors and no bounding super-triangle distorts the hull.
//
// Ties: a point exactly on the circumcircle of a triangle is resolved by a symbolic perturbation of
// the lifted points (z = x^2 + y^2 + eps_k, eps_k decreasing with the key k): the sign of a zero
// in-circle determinant is that of the cofactor of the highest-key point whose cofactor is non-zero
// (Edelsbrunner–Mücke, "Simulation of Simplicity", 1990). This is a regular triangulation with
// infinitesimal weights, in general position, so every cavity is star-shaped around the new point
// and the result is one Delaunay triangulation of the unperturbed points. Keys that are invariant
// under the periodic translations make every image of a degenerate patch break its ties the same
// way.
#include <cmath>
#include <cstdint>
#include <memory>
#include <new>
#include <span>
#include <utility>
#include <vector>

#include "kernels/predicates.h"

namespace shearcell::delaunay_detail {

inline constexpr std::int32_t kInfinite = -1;

/// Exact predicates on points with exact double coordinates. The core applies the static filter
/// (`bounds`) itself on the coordinates it carries; the slow paths run the dynamic filter, then the
/// exact stage.
struct PlanarGeometry {
  const Point2* points;
  predicates::StaticBounds bounds;  ///< for the extent of all points

  int orient(std::int32_t a, std::int32_t b, std::int32_t c) const {
    const double d = predicates::orient2d_determinant(points[a], points[b], points[c]);
    if (d > bounds.orient) return 1;
    if (d < -bounds.orient) return -1;
    return orient_slow(a, b, c);
  }
  int orient_slow(std::int32_t a, std::int32_t b, std::int32_t c) const;
  int incircle_slow(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const;
};

/// Exact predicates on periodic images whose stored coordinates are rounded: the exact image of
/// vertex v is grain + i (L, 0) + j (offset, H), with grain and (i, j) read from its key. The
/// filters are widened by the rounding error; the exact stage works on the exact images.
struct PeriodicGeometry {
  const Point2* points;             ///< rounded coordinates, per vertex
  const std::int64_t* keys;         ///< PeriodicKey encoding, per vertex
  const Point2* grains;             ///< the real grains' exact coordinates
  Point2 lattice_u, lattice_w;      ///< (L, 0) and (offset, H)
  double coordinate_error;          ///< bound on |rounded - exact| over all vertices
  predicates::StaticBounds bounds;  ///< for the extent of all points and coordinate_error

  int orient(std::int32_t a, std::int32_t b, std::int32_t c) const {
    const double d = predicates::orient2d_determinant(points[a], points[b], points[c]);
    if (d > bounds.orient) return 1;
    if (d < -bounds.orient) return -1;
    return orient_slow(a, b, c);
  }
  int orient_slow(std::int32_t a, std::int32_t b, std::int32_t c) const;
  int incircle_slow(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const;
  predicates::SumPoint exact(std::int32_t v) const;
};

/// Key of a periodic image: grain in the high bits, then j and i biased by kImageBias. Ordering by
/// key is ordering by (grain, j, i), and a translation by (di, dj) adds the same amount to every
/// key, so comparisons between images of distinct grains are translation invariant.
struct PeriodicKey {
  static constexpr int kImageBits = 10;
  static constexpr std::int64_t kImageBias = 1 << (kImageBits - 1);
  static constexpr std::int64_t kImageMask = (1 << kImageBits) - 1;
  static constexpr std::int64_t make(std::int32_t grain, int i, int j) {
    return (static_cast<std::int64_t>(grain) << (2 * kImageBits)) |
           ((j + kImageBias) << kImageBits) | (i + kImageBias);
  }
  static constexpr std::int32_t grain(std::int64_t key) {
    return static_cast<std::int32_t>(key >> (2 * kImageBits));
  }
  static constexpr int i(std::int64_t key) {
    return static_cast<int>((key & kImageMask) - kImageBias);
  }
  static constexpr int j(std::int64_t key) {
    return static_cast<int>(((key >> kImageBits) & kImageMask) - kImageBias);
  }
  /// The amount added to a key by the translation that brings image (i, j) to (0, 0).
  static constexpr std::int64_t shift_to_real(std::int64_t key) {
    return -((static_cast<std::int64_t>(j(key)) << kImageBits) + i(key));
  }
  static constexpr bool is_real(std::int64_t key) {
    return (key & ((kImageMask << kImageBits) | kImageMask)) ==
           ((kImageBias << kImageBits) | kImageBias);
  }
  static constexpr int kMaxImage = static_cast<int>(kImageBias) - 1;
};

/// Grows a vector's capacity with headroom, so later frames of similar size never reallocate.
template <class T, class Allocator>
void reserve_with_headroom(std::vector<T, Allocator>& v, std::size_t needed) {
  if (v.capacity() < needed) v.reserve(needed + needed / 4 + 16);
}

/// std::allocator, except that an element made without a value is default-initialized: for buffers
/// that every frame writes before it reads them (the triangle records above all), sizing them then
/// costs no pass that zeroes a few megabytes, which a new object's first frame would pay for.
template <class T>
struct UninitializedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    if constexpr (sizeof...(Args) == 0) {
      ::new (static_cast<void*>(p)) U;
    } else {
      ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
  }
};

/// A vector for buffers that every frame fills before reading: growing it writes nothing.
template <class T>
using Buffer = std::vector<T, UninitializedAllocator<T>>;

class TriangulationCore {
 public:
  /// Point coordinates, in insertion order (the caller sorts them spatially).
  Buffer<Point2> points;
  /// Symbolic-perturbation priority of each point; distinct for distinct points.
  Buffer<std::int64_t> keys;
  /// Optional locality hint: a grid cell per point (cells.size() == points.size()) and the number
  /// of cells. A walk that would start far from its point may start from the last triangle made in
  /// the point's cell instead.
  Buffer<std::uint32_t> cells;
  std::size_t cell_count = 0;
  /// Points not inserted because they coincide with an earlier point: (point, existing vertex).
  std::vector<std::int32_t> duplicates, duplicate_of;

  /// Triangulates points[0..n) in order; resets the previous result but keeps every buffer.
  template <class Geometry>
  void triangulate(const Geometry& geometry);

  std::size_t triangle_count() const { return triangle_count_; }
  /// Vertex k of triangle t (counter-clockwise), or kInfinite.
  std::int32_t vertex(std::int32_t t, int k) const { return triangles_[t].vertices.index[k]; }
  /// The stored coordinates of vertex k of triangle t (NaN for the infinite vertex).
  Point2 corner(std::int32_t t, int k) const { return triangles_[t].corner[k]; }
  /// The triangle across the edge opposite vertex k of triangle t.
  std::int32_t neighbor(std::int32_t t, int k) const { return triangles_[t].across[k] >> 2; }
  /// The slot of that edge in the neighbour: the edge is opposite its vertex neighbor_slot(t, k).
  int neighbor_slot(std::int32_t t, int k) const { return triangles_[t].across[k] & 3; }
  bool is_infinite(std::int32_t t) const {
    const TriangleVertices& v = triangles_[t].vertices;
    return (v.index[0] | v.index[1] | v.index[2]) < 0;
  }

 private:
  struct TriangleVertices {
    std::int32_t index[3];
  };
  struct alignas(64) Triangle {
    // First cache line: the walk's.
    Point2 corner[3];        // vertex coordinates; NaN for the infinite vertex
    std::int32_t across[3];  // edge handles, see above
    std::int32_t unused;
    // Second: written with the corners (only a new triangle gets corners), so never stale.
    predicates::CircleCoefficients circle;  // NaN for an infinite triangle
    TriangleVertices vertices;
    std::int32_t unused_too[7];
  };
  static_assert(sizeof(Triangle) == 128);

  template <class Geometry>
  bool start(const Geometry& geometry);
  template <class Geometry>
  void insert(const Geometry& geometry, std::int32_t p);
  template <class Geometry>
  std::int32_t locate(const Geometry& geometry, std::int32_t p, std::int32_t& duplicate) const;
  template <class Geometry>
  int exit_edge(const Geometry& geometry, std::int32_t t, std::int32_t p) const;
  /// Whether a triangle has the infinite vertex: NaN coordinates make the sum NaN (finite ones
  /// cannot: a sum of three finite doubles overflows to one infinity, never to inf - inf).
  static bool is_nowhere(const Triangle& t) {
    return std::isnan(t.corner[0].x + t.corner[1].x + t.corner[2].x);
  }
  template <class Geometry>
  bool in_conflict(const Geometry& geometry, double bound, const Triangle& tri, std::int32_t t,
                   Point2 q, std::int32_t p) const;
  /// The circle test of a triangle from its corners (apex: corner 2), NaN if it is infinite.
  static predicates::CircleCoefficients circle_of(const Triangle& tri);
  /// Whether a triangle's stored circle is the one its corners make (for assertions).
  static bool circle_is_current(const Triangle& tri);
  void grow_scratch();
  template <class Geometry>
  bool undecided_conflict(const Geometry& geometry, std::int32_t t, std::int32_t p) const;
  template <class Geometry>
  int tie_break(const Geometry& geometry, std::int32_t a, std::int32_t b, std::int32_t c,
                std::int32_t d) const;

  // [0, triangle_count_) in use.
  Buffer<Triangle> triangles_;
  std::size_t triangle_count_ = 0;
  // Scratch of one insertion, of one length (doubled, rarely, when a cavity could outgrow it):
  // the slots the new triangles take (two new ones, then the cavity's), and the stack of edges
  // still to look across.
  std::vector<std::int32_t> slots_;
  std::vector<std::int32_t> pending_;
  std::vector<std::int32_t> cell_triangle_;  // per cell: a triangle made there this frame, or -1
  std::int32_t last_triangle_ = 0;
};

}  // namespace shearcell::delaunay_detail
