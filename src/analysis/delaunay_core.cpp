#include "src/analysis/delaunay_core.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>

namespace shearcell::delaunay_detail {
namespace {

// For k in 0..2: kNext[k] = (k + 1) % 3 and kNext[k + 1] = (k + 2) % 3.
constexpr std::array<int, 4> kNext = {1, 2, 0, 1};

// True when p lies strictly between u and w, all three on one line.
bool strictly_between(Point2 p, Point2 u, Point2 w) {
  if (u.x != w.x) return std::min(u.x, w.x) < p.x && p.x < std::max(u.x, w.x);
  return std::min(u.y, w.y) < p.y && p.y < std::max(u.y, w.y);
}

constexpr std::int32_t handle(std::int32_t triangle, int slot) {
  return 4 * triangle + slot;
}

// The coordinates stored for the infinite vertex: every filter on them fails.
constexpr Point2 kNowhere{std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::quiet_NaN()};

}  // namespace

int PlanarGeometry::orient_slow(std::int32_t a, std::int32_t b, std::int32_t c) const {
  const double d = predicates::orient2d(points[a], points[b], points[c]);
  return (d > 0.0) - (d < 0.0);
}

int PlanarGeometry::incircle_slow(std::int32_t a, std::int32_t b, std::int32_t c,
                                  std::int32_t d) const {
  const double s = predicates::incircle(points[a], points[b], points[c], points[d]);
  return (s > 0.0) - (s < 0.0);
}

predicates::SumPoint PeriodicGeometry::exact(std::int32_t v) const {
  const std::int64_t key = keys[v];
  return predicates::translated_point(grains[PeriodicKey::grain(key)], PeriodicKey::i(key),
                                      PeriodicKey::j(key), lattice_u, lattice_w);
}

int PeriodicGeometry::orient_slow(std::int32_t a, std::int32_t b, std::int32_t c) const {
  if (coordinate_error == 0.0) {
    const double d = predicates::orient2d(points[a], points[b], points[c]);
    return (d > 0.0) - (d < 0.0);
  }
  const int s =
      predicates::orient2d_sign_filtered(points[a], points[b], points[c], coordinate_error);
  if (s != 0) return s;
  return predicates::orient2d_sign(exact(a), exact(b), exact(c));
}

int PeriodicGeometry::incircle_slow(std::int32_t a, std::int32_t b, std::int32_t c,
                                    std::int32_t d) const {
  if (coordinate_error == 0.0) {
    const double s = predicates::incircle(points[a], points[b], points[c], points[d]);
    return (s > 0.0) - (s < 0.0);
  }
  const int s = predicates::incircle_sign_filtered(points[a], points[b], points[c], points[d],
                                                   coordinate_error);
  if (s != 0) return s;
  return predicates::incircle_sign(exact(a), exact(b), exact(c), exact(d));
}

template <class Geometry>
void TriangulationCore::triangulate(const Geometry& geometry) {
  const std::size_t n = points.size();
  duplicates.clear();
  duplicate_of.clear();
  triangle_count_ = 0;
  random_state_ = 0x9e3779b9u;  // the same walk every frame: results are reproducible
  // n points make 2n - 2 triangles including the infinite ones; cavity slots are reused.
  const std::size_t max_triangles = 2 * n + 2;
  reserve_with_headroom(triangles_, max_triangles);
  reserve_with_headroom(vertices_, max_triangles);
  if (triangles_.size() < max_triangles) triangles_.resize(max_triangles, Triangle{});
  if (vertices_.size() < max_triangles) vertices_.resize(max_triangles, TriangleVertices{});
  reserve_with_headroom(edge_starting_at_, n + 1);
  edge_starting_at_.resize(n + 1);
  const std::size_t hint_cells = cells.size() == n ? cell_count : 0;
  reserve_with_headroom(cell_triangle_, hint_cells);
  cell_triangle_.assign(hint_cells, -1);
  // Cavities hold a handful of triangles; the scratch arrays start large enough for the rare big
  // one and double when full.
  if (cavity_.size() < 1024) cavity_.resize(1024);
  if (boundary_.size() < 1024) boundary_.resize(1024);
  if (!start(geometry)) return;
  const std::int32_t first = vertices_[0].index[0], second = vertices_[0].index[1];
  const std::int32_t third = vertices_[0].index[2];
  for (std::size_t i = 0; i < n; ++i) {
    const auto p = static_cast<std::int32_t>(i);
    if (p != first && p != second && p != third) insert(geometry, p);
  }
}

template <class Geometry>
bool TriangulationCore::start(const Geometry& geometry) {
  const auto n = static_cast<std::int32_t>(points.size());
  if (n < 3) return false;
  const Point2 origin = points[0];
  std::int32_t b = 1;
  while (b < n && points[b].x == origin.x && points[b].y == origin.y) ++b;
  std::int32_t c = b + 1;
  int turn = 0;
  for (; c < n; ++c) {
    turn = geometry.orient(0, b, c);
    if (turn != 0) break;
  }
  if (c >= n) return false;  // every point on one line: no triangle
  if (turn < 0) std::swap(b, c);
  // (0, b, c) and the three infinite triangles beyond its edges:
  // 1 = (c, b, inf), 2 = (0, c, inf), 3 = (b, 0, inf).
  const std::int32_t v[4][3] = {{0, b, c}, {c, b, kInfinite}, {0, c, kInfinite}, {b, 0, kInfinite}};
  const std::int32_t across[4][3] = {{handle(1, 2), handle(2, 2), handle(3, 2)},
                                     {handle(3, 1), handle(2, 0), handle(0, 0)},
                                     {handle(1, 1), handle(3, 0), handle(0, 1)},
                                     {handle(2, 1), handle(1, 0), handle(0, 2)}};
  for (int t = 0; t < 4; ++t) {
    for (int k = 0; k < 3; ++k) {
      vertices_[t].index[k] = v[t][k];
      triangles_[t].corner[k] = v[t][k] == kInfinite ? kNowhere : points[v[t][k]];
      triangles_[t].across[k] = across[t][k];
    }
    triangles_[t].mark = 0;
  }
  triangle_count_ = 4;
  last_triangle_ = 0;
  return true;
}

template <class Geometry>
std::int32_t TriangulationCore::locate(const Geometry& geometry, std::int32_t p,
                                       std::int32_t& duplicate) {
  // Visibility walk from the last new triangle: cross any edge that has p strictly beyond it. The
  // order of the two candidate edges is random, which makes the walk terminate on any
  // triangulation.
  const Triangle* const triangles = triangles_.data();
  const Point2 q = points[p];
  std::int32_t t = last_triangle_;
  if (!cell_triangle_.empty()) {
    // Start from the last triangle made in p's cell if it is nearer than the last one made at all
    // (BRIO rounds revisit cells that earlier rounds already refined). Slots get reused, so the
    // hint may now be any triangle, possibly infinite: then it is not used.
    const std::int32_t hint = cell_triangle_[cells[p]];
    if (hint >= 0) {
      const Point2 h = triangles[hint].corner[0], l = triangles[t].corner[0];
      const double hint_distance = (h.x - q.x) * (h.x - q.x) + (h.y - q.y) * (h.y - q.y);
      const double last_distance = (l.x - q.x) * (l.x - q.x) + (l.y - q.y) * (l.y - q.y);
      const Triangle& candidate = triangles[hint];
      const bool finite = !std::isnan(candidate.corner[0].x) &&
                          !std::isnan(candidate.corner[1].x) && !std::isnan(candidate.corner[2].x);
      if (finite && hint_distance < last_distance) t = hint;
    }
  }
  // Is p strictly beyond edge k of triangle t (the edge opposite vertex k)?
  const auto beyond = [&](std::int32_t t, int k) {
    const Triangle& tri = triangles[t];
    const double d =
        predicates::orient2d_determinant(tri.corner[kNext[k]], tri.corner[kNext[k + 1]], q);
    if (d < -geometry.bounds.orient) return true;
    if (d > geometry.bounds.orient) return false;
    return geometry.orient_slow(vertices_[t].index[kNext[k]], vertices_[t].index[kNext[k + 1]], p) <
           0;
  };
  // First triangle: any of its three edges; afterwards only the two other than the one just
  // crossed (p is known to lie on its inner side), in random order.
  int entry = -1;
  for (int k = 0; k < 3; ++k) {
    if (beyond(t, k)) {
      entry = k;
      break;
    }
  }
  while (entry >= 0) {
    const std::int32_t handle_across = triangles[t].across[entry];
    t = handle_across >> 2;
    const Triangle& entered = triangles[t];
    if (std::isnan(entered.corner[0].x) || std::isnan(entered.corner[1].x) ||
        std::isnan(entered.corner[2].x)) {
      return t;  // p is outside the hull, beyond this hull edge
    }
    const int slot = handle_across & 3;  // the crossed edge, seen from t
    const bool swap = next_random() & 1u;
    const int first = kNext[slot + (swap ? 1 : 0)], second = kNext[slot + (swap ? 0 : 1)];
    entry = beyond(t, first) ? first : (beyond(t, second) ? second : -1);
  }
  for (int k = 0; k < 3; ++k) {
    const Point2 corner = triangles[t].corner[k];
    if (corner.x == q.x && corner.y == q.y) {
      duplicate = vertices_[t].index[k];
      return -1;
    }
  }
  return t;
}

template <class Geometry>
int TriangulationCore::tie_break(const Geometry& geometry, std::int32_t a, std::int32_t b,
                                 std::int32_t c, std::int32_t d) const {
  // d is exactly on the circle of (a, b, c). The lifted point with the largest key moves most.
  // Raising the lift of a, b, c or d changes the determinant by the cofactor orient(d,b,c),
  // orient(d,c,a), orient(d,a,b) or -orient(a,b,c) respectively; the last is never zero, so the
  // loop always decides.
  std::array<std::int32_t, 4> order = {a, b, c, d};
  std::sort(order.begin(), order.end(),
            [this](std::int32_t u, std::int32_t w) { return keys[u] > keys[w]; });
  for (const std::int32_t v : order) {
    int cofactor;
    if (v == a) {
      cofactor = geometry.orient(d, b, c);
    } else if (v == b) {
      cofactor = geometry.orient(d, c, a);
    } else if (v == c) {
      cofactor = geometry.orient(d, a, b);
    } else {
      cofactor = -geometry.orient(a, b, c);
    }
    if (cofactor != 0) return cofactor;
  }
  return -1;  // unreachable for a non-degenerate triangle (a, b, c)
}

template <class Geometry>
bool TriangulationCore::undecided_conflict(const Geometry& geometry, std::int32_t t,
                                           std::int32_t p) const {
  const std::int32_t a = vertices_[t].index[0], b = vertices_[t].index[1];
  const std::int32_t c = vertices_[t].index[2];
  if ((a | b | c) >= 0) {
    const int s = geometry.incircle_slow(a, b, c, p);
    if (s != 0) return s > 0;
    return tie_break(geometry, a, b, c, p) > 0;
  }
  // Through infinity: the "circumdisk" of hull edge u -> w is the open half-plane beyond it plus
  // the open edge itself (the limit of the circles through u and w).
  const std::int32_t u = a < 0 ? b : (b < 0 ? c : a);
  const std::int32_t w = a < 0 ? c : (b < 0 ? a : b);
  const int side = geometry.orient(u, w, p);
  if (side != 0) return side > 0;
  return strictly_between(points[p], points[u], points[w]);
}

template <class Geometry>
inline bool TriangulationCore::in_conflict(const Geometry& geometry, const Triangle* triangles,
                                           std::int32_t t, Point2 q, std::int32_t p) const {
  // The static filter on the carried coordinates decides almost always; NaN corners (infinite
  // triangles) and near-cocircular cases fall through to the exact path.
  const Triangle& tri = triangles[t];
  const double s = predicates::incircle_determinant(tri.corner[0], tri.corner[1], tri.corner[2], q);
  if (s > geometry.bounds.incircle) return true;
  if (s < -geometry.bounds.incircle) return false;
  return undecided_conflict(geometry, t, p);
}

template <class T>
void TriangulationCore::grow_scratch(std::vector<T>& scratch) {
  scratch.resize(2 * scratch.size());
}

template <class Geometry>
void TriangulationCore::insert(const Geometry& geometry, std::int32_t p) {
  std::int32_t duplicate = -1;
  const std::int32_t located = locate(geometry, p, duplicate);
  if (located < 0) {
    duplicates.push_back(p);
    duplicate_of.push_back(duplicate);
    return;
  }
  // Two marks per insertion: in the cavity, or tested and kept.
  stamp_ += 2;
  if (stamp_ < 2) {  // wrapped after 2^31 insertions: forget every old mark
    for (Triangle& t : triangles_) t.mark = 0;
    stamp_ = 2;
  }
  const std::uint32_t in_cavity = stamp_, kept = stamp_ + 1;
  // Raw pointers: nothing below reallocates these arrays, and the compiler cannot know that.
  Triangle* const triangles = triangles_.data();
  TriangleVertices* const vertices = vertices_.data();
  std::int32_t* const starting_at = edge_starting_at_.data();
  const Point2 q = points[p];

  // The cavity: the triangles whose circumdisk contains p, grown breadth-first from the one that
  // contains it. Each edge to a kept triangle is a boundary edge, recorded with the handle through
  // which the kept triangle must point at the new triangle. The scratch arrays are used up to
  // their size and grown (rarely) when full.
  std::int32_t* cavity = cavity_.data();
  BoundaryEdge* boundary = boundary_.data();
  std::size_t cavity_count = 0, boundary_count = 0;
  triangles[located].mark = in_cavity;
  cavity[cavity_count++] = located;
  for (std::size_t i = 0; i < cavity_count; ++i) {
    const std::int32_t c = cavity[i];
    const Triangle& t = triangles[c];
    for (int k = 0; k < 3; ++k) {
      const std::int32_t outside = t.across[k];
      Triangle& across = triangles[outside >> 2];
      if (across.mark == in_cavity) continue;
      if (across.mark != kept && in_conflict(geometry, triangles, outside >> 2, q, p)) {
        across.mark = in_cavity;
        if (cavity_count == cavity_.size()) {
          grow_scratch(cavity_);
          cavity = cavity_.data();
        }
        cavity[cavity_count++] = outside >> 2;
        continue;
      }
      across.mark = kept;
      if (boundary_count == boundary_.size()) {
        grow_scratch(boundary_);
        boundary = boundary_.data();
      }
      boundary[boundary_count++] = {t.corner[kNext[k]], t.corner[kNext[k + 1]],
                                    vertices[c].index[kNext[k]], vertices[c].index[kNext[k + 1]],
                                    outside};
    }
  }

  // Fan p to the boundary: one triangle (a, b, p) per boundary edge, in the cavity's slots plus two
  // new ones (a star-shaped cavity of f triangles has f + 2 boundary edges).
  assert(boundary_count == cavity_count + 2);
  while (cavity_count < boundary_count) {
    if (cavity_count == cavity_.size()) {
      grow_scratch(cavity_);
      cavity = cavity_.data();
    }
    cavity[cavity_count++] = static_cast<std::int32_t>(triangle_count_++);
  }
  for (std::size_t i = 0; i < boundary_count; ++i) {
    const std::int32_t id = cavity[i];
    const BoundaryEdge& edge = boundary[i];
    Triangle& t = triangles[id];
    t.corner[0] = edge.corner_a;
    t.corner[1] = edge.corner_b;
    t.corner[2] = q;
    t.across[2] = edge.outside;
    vertices[id] = {{edge.a, edge.b, p}};
    triangles[edge.outside >> 2].across[edge.outside & 3] = handle(id, 2);
    starting_at[edge.a + 1] = id;
  }
  // Triangle (a, b, p) meets (b, c, p) across edge (b, p): its slot 0, the other's slot 1.
  for (std::size_t i = 0; i < boundary_count; ++i) {
    const std::int32_t id = cavity[i];
    const std::int32_t following = starting_at[boundary[i].b + 1];
    triangles[id].across[0] = handle(following, 1);
    triangles[following].across[1] = handle(id, 0);
  }
  // Walk from a finite new triangle next time; one of (a, b, p) with a, b finite always exists.
  last_triangle_ = cavity[0];
  for (std::size_t i = 0; i < boundary_count; ++i) {
    if ((boundary[i].a | boundary[i].b) >= 0) {
      last_triangle_ = cavity[i];
      break;
    }
  }
  if (!cell_triangle_.empty()) cell_triangle_[cells[p]] = last_triangle_;
}

template void TriangulationCore::triangulate<PlanarGeometry>(const PlanarGeometry&);
template void TriangulationCore::triangulate<PeriodicGeometry>(const PeriodicGeometry&);

}  // namespace shearcell::delaunay_detail
