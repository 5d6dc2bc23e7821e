#include "src/analysis/delaunay_core.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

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

constexpr std::size_t kInitialScratch = 1024;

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
  // n points make 2n - 2 triangles including the infinite ones; cavity slots are reused.
  const std::size_t max_triangles = 2 * n + 2;
  reserve_with_headroom(triangles_, max_triangles);
  if (triangles_.size() < max_triangles) triangles_.resize(max_triangles);
  const std::size_t hint_cells = cells.size() == n ? cell_count : 0;
  reserve_with_headroom(cell_triangle_, hint_cells);
  cell_triangle_.assign(hint_cells, -1);
  // Cavities hold a handful of triangles; the scratch arrays start large enough for the rare big
  // one and double when one could outgrow them.
  if (slots_.size() < kInitialScratch) {
    slots_.resize(kInitialScratch);
    pending_.resize(kInitialScratch);
  }
  if (!start(geometry)) return;
  const std::int32_t first = triangles_[0].vertices.index[0],
                     second = triangles_[0].vertices.index[1];
  const std::int32_t third = triangles_[0].vertices.index[2];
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
      triangles_[t].vertices.index[k] = v[t][k];
      triangles_[t].corner[k] = v[t][k] == kInfinite ? kNowhere : points[v[t][k]];
      triangles_[t].across[k] = across[t][k];
    }
    triangles_[t].circle = circle_of(triangles_[t]);
  }
  triangle_count_ = 4;
  last_triangle_ = 0;
  return true;
}

template <class Geometry>
std::int32_t TriangulationCore::locate(const Geometry& geometry, std::int32_t p,
                                       std::int32_t& duplicate) const {
  // Visibility walk from the last new triangle: cross an edge that has p strictly beyond it, until
  // none has. On a Delaunay triangulation every such walk ends, whatever edge it picks (Devillers,
  // Pion, Teillaud, "Walking in a triangulation", 2002): crossing edge e from t to t' towards p
  // cannot raise the power of p with respect to the circumcircle (the circles of t and t' meet on
  // e, and p is on the side of t'), so a cycle would keep it constant, i.e. run through triangles
  // of one empty circle, which tile part of a convex polygon with a tree as dual graph, and walking
  // around in a tree crosses some edge both ways, which would put p strictly on both sides of it.
  // So no random choice is needed: the walk takes the edge p is farthest beyond (the most negative
  // orientation, a straight line's choice), and finds it with selects rather than branches.
  const Triangle* const triangles = triangles_.data();
  const Point2 q = points[p];
  const double bound = geometry.bounds.orient;
  std::int32_t t = last_triangle_;
  if (!cell_triangle_.empty()) {
    // The next point is usually a triangle or two from the last new triangle. When it is farther
    // than a few of that triangle's edges (a jump along the curve, or a BRIO round starting over),
    // start instead from the last triangle made in p's cell if that is nearer (rounds revisit cells
    // that earlier rounds refined). Asked only then, since the hint is seldom in cache. Slots get
    // reused, so the hint may now be any triangle, possibly infinite: then it is not used.
    const Triangle& last = triangles[t];
    const Point2 l = last.corner[0], m = last.corner[1];
    const double last_distance = (l.x - q.x) * (l.x - q.x) + (l.y - q.y) * (l.y - q.y);
    const double edge = (m.x - l.x) * (m.x - l.x) + (m.y - l.y) * (m.y - l.y);
    const std::int32_t hint = cell_triangle_[cells[p]];
    if (last_distance > 16.0 * edge && hint >= 0) {
      const Triangle& candidate = triangles[hint];
      const Point2 h = candidate.corner[0];
      const double hint_distance = (h.x - q.x) * (h.x - q.x) + (h.y - q.y) * (h.y - q.y);
      if (!is_nowhere(candidate) && hint_distance < last_distance) t = hint;
    }
  }
  for (;;) {
    // Each edge's orientation towards p, positive on the triangle's side. The static filter
    // certifies a sign beyond the bound; the edge just crossed has p exactly on the inner side, so
    // it never computes below -bound and is never picked again.
    const Triangle& tri = triangles[t];
    const double d0 = predicates::orient2d_determinant(tri.corner[1], tri.corner[2], q);
    const double d1 = predicates::orient2d_determinant(tri.corner[2], tri.corner[0], q);
    const double d2 = predicates::orient2d_determinant(tri.corner[0], tri.corner[1], q);
    int k = d1 < d0 ? 1 : 0;
    double d = std::min(d0, d1);
    k = d2 < d ? 2 : k;
    d = std::min(d, d2);
    if (!(d < -bound)) {
      if (d > bound) return t;  // p strictly inside
      k = exit_edge(geometry, t, p);
      if (k < 0) {
        // p in the closed triangle: at one of its corners it is a duplicate.
        for (int m = 0; m < 3; ++m) {
          const Point2 corner = tri.corner[m];
          if (corner.x == q.x && corner.y == q.y) {
            duplicate = triangles_[t].vertices.index[m];
            return -1;
          }
        }
        return t;
      }
    }
    t = tri.across[k] >> 2;
    if (is_nowhere(triangles[t])) return t;  // p is outside the hull, beyond this hull edge
  }
}

template <class Geometry>
int TriangulationCore::exit_edge(const Geometry& geometry, std::int32_t t, std::int32_t p) const {
  // The filter left some edge undecided: an edge with p strictly beyond it, exactly, or -1.
  for (int k = 0; k < 3; ++k) {
    if (geometry.orient(triangles_[t].vertices.index[kNext[k]],
                        triangles_[t].vertices.index[kNext[k + 1]], p) < 0) {
      return k;
    }
  }
  return -1;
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
  const std::int32_t a = triangles_[t].vertices.index[0], b = triangles_[t].vertices.index[1];
  const std::int32_t c = triangles_[t].vertices.index[2];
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

predicates::CircleCoefficients TriangulationCore::circle_of(const Triangle& tri) {
  // The same operations as the fan in insert(), which shares the lifts between neighbors: the
  // results are bit-identical.
  const Point2 apex = tri.corner[2];
  const double bx = tri.corner[0].x - apex.x, by = tri.corner[0].y - apex.y;
  const double cx = tri.corner[1].x - apex.x, cy = tri.corner[1].y - apex.y;
  return predicates::CircleCoefficients::make(bx, by, predicates::CircleCoefficients::lift(bx, by),
                                              cx, cy, predicates::CircleCoefficients::lift(cx, cy));
}

bool TriangulationCore::circle_is_current(const Triangle& tri) {
  // Bitwise, so that the NaN circles of infinite triangles compare equal too.
  const predicates::CircleCoefficients fresh = circle_of(tri);
  // NOLINTNEXTLINE(bugprone-suspicious-memory-comparison): bitwise on purpose (above)
  return std::memcmp(&fresh, &tri.circle, sizeof fresh) == 0;
}

template <class Geometry>
inline bool TriangulationCore::in_conflict(const Geometry& geometry, double bound,
                                           const Triangle& tri, std::int32_t t, Point2 q,
                                           std::int32_t p) const {
  // The static filter on the triangle's prepared circle decides almost always; NaN corners
  // (infinite triangles, whose coefficients are NaN too) and near-cocircular cases fall through to
  // the exact path.
  assert(circle_is_current(tri));
  const double s = tri.circle.test(tri.corner[2], q);
  if (s > bound) return true;
  if (s < -bound) return false;
  [[unlikely]] return undecided_conflict(geometry, t, p);
}

void TriangulationCore::grow_scratch() {
  // A cavity is a set of distinct triangles, so one as large as the triangulation means the
  // search has gone round in circles, which exact predicates rule out.
  if (slots_.size() > 2 * triangle_count_ + 16) {
    throw std::logic_error("Delaunay: a cavity grew beyond the triangulation");
  }
  slots_.resize(2 * slots_.size());
  pending_.resize(2 * pending_.size());
}

// Locate, cavity search and re-triangulation in one function: the hot path of every
// triangulation (bench_delaunay_cgal guards it), its state shared across the three.
template <class Geometry>
void TriangulationCore::insert(  // NOLINT(readability-function-size)
    const Geometry& geometry, std::int32_t p) {
  std::int32_t duplicate = -1;
  const std::int32_t located = locate(geometry, p, duplicate);
  if (located < 0) {
    duplicates.push_back(p);
    duplicate_of.push_back(duplicate);
    return;
  }
  // Raw pointers: nothing below reallocates these arrays but grow_scratch(), after which they are
  // fetched again; the compiler cannot know that.
  Triangle* const triangles = triangles_.data();
  const Point2 q = points[p];
  std::int32_t* slots = slots_.data();
  std::int32_t* pending = pending_.data();

  // The cavity: the triangles whose circumdisk contains p, grown depth-first from the one that
  // contains p, each triangle's edges taken counter-clockwise from the one it was entered by. The
  // cavity is a disk with no vertex inside (every vertex stays in the new triangulation), so its
  // triangles form a tree across their shared edges: no triangle is reached twice and none needs
  // marking, and the edges to kept triangles come out in counter-clockwise order around the
  // boundary. (A kept triangle with two edges on the boundary is tested twice, with the same
  // exact answer.) The stack holds handles of edges as seen from beyond, read from a cavity
  // triangle when it joins; after that nothing reads the cavity triangle again, so its slot is
  // free at once.
  //
  // So the fan of new triangles (a, b, p), one per boundary edge a -> b, is built as the boundary
  // comes out: triangle i takes slot i of a list that starts with two new slots and goes on with
  // the cavity's triangles in the order they joined. Edge i is known when it is found except for
  // its end b, which is the start of edge i + 1: triangle i is finished then (corner and vertex 1,
  // and its neighbor across (b, p), slot 1 of triangle i + 1), and the last with the first. The
  // list is always long enough: an edge joining the cavity leaves one more edge pending, an edge
  // to a kept triangle one fewer, and the search starts with one triangle and three pending
  // edges, so after f joined and b boundary edges came out, f + 2 - b edges are pending, at least
  // one until the end; then b = f + 2, and a disk of f triangles with no inner vertex has exactly
  // f + 2 boundary edges, so every slot is used.
  //
  // Capacity: at most f + 2 edges are pending and f + 2 slots listed; the arrays grow before a
  // triangle joins that would overflow either (slots_limit: the last slot the list may end before).
  const double circle_bound = geometry.bounds.circle;  // stores below could alias it
  std::int32_t* slots_end = slots + 3;
  const std::int32_t* slots_limit = slots + slots_.size() - 1;
  std::int32_t* pending_top = pending + 3;
  slots[0] = static_cast<std::int32_t>(triangle_count_++);
  slots[1] = static_cast<std::int32_t>(triangle_count_++);
  slots[2] = located;
  pending[0] = triangles[located].across[2];
  pending[1] = triangles[located].across[1];
  pending[2] = triangles[located].across[0];

  // The next walk starts from a new triangle, finite (one of (a, b, p) with a, b finite always
  // exists) and preferably the one whose wedge at p holds the next point, which is usually near p:
  // the walk then need not turn around p first. Only a hint, so plain floating point serves; NaN
  // (infinite) corners fail both comparisons.
  const Point2 ahead = static_cast<std::size_t>(p) + 1 < points.size() ? points[p + 1] : q;
  const double ahead_x = ahead.x - q.x, ahead_y = ahead.y - q.y;
  std::int32_t facing = -1;

  // Each new triangle (a, b, p) gets its circle with apex p once b is known. The differences of a
  // boundary vertex to p and its lift serve both triangles it is a corner of.
  const std::int32_t* fan = slots;  // the slot of the next boundary edge
  std::int32_t first = -1, previous = -1;
  double previous_side = 0.0;
  double previous_x = 0.0, previous_y = 0.0, previous_lift = 0.0;
  double first_x = 0.0, first_y = 0.0, first_lift = 0.0;
  do {
    const std::int32_t outside = *--pending_top;
    const std::int32_t beyond = outside >> 2;
    const int slot = outside & 3;  // the edge, opposite this vertex of `beyond`
    Triangle& tri = triangles[beyond];
    if (in_conflict(geometry, circle_bound, tri, beyond, q, p)) {
      if (slots_end > slots_limit) [[unlikely]] {
        const std::ptrdiff_t fan_used = fan - slots, slots_used = slots_end - slots;
        const std::ptrdiff_t pending_used = pending_top - pending;
        grow_scratch();
        slots = slots_.data();
        pending = pending_.data();
        fan = slots + fan_used;
        slots_end = slots + slots_used;
        slots_limit = slots + slots_.size() - 1;
        pending_top = pending + pending_used;
      }
      *slots_end++ = beyond;
      // The next edge counter-clockwise after the entry edge is slot + 1: it goes on top.
      pending_top[0] = tri.across[kNext[slot + 1]];
      pending_top[1] = tri.across[kNext[slot]];
      pending_top += 2;
      continue;
    }
    // A boundary edge: seen from the kept triangle it runs b -> a, so a is its vertex slot + 2.
    const int start = kNext[slot + 1];
    const Point2 corner = tri.corner[start];
    const std::int32_t from = triangles[beyond].vertices.index[start];
    const std::int32_t id = *fan++;
    Triangle& t = triangles[id];
    t.corner[0] = corner;
    t.corner[2] = q;
    t.across[1] = handle(previous, 0);  // the first one's is set at the end
    t.across[2] = outside;
    triangles[id].vertices.index[0] = from;
    triangles[id].vertices.index[2] = p;
    tri.across[slot] = handle(id, 2);
    const double from_x = corner.x - q.x, from_y = corner.y - q.y;
    const double from_lift = predicates::CircleCoefficients::lift(from_x, from_y);
    const double from_side = from_x * ahead_y - from_y * ahead_x;
    if (previous >= 0) {
      // Finish the previous triangle (a, b, p): b is this edge's start.
      Triangle& finished = triangles[previous];
      finished.corner[1] = corner;
      finished.across[0] = handle(id, 1);
      triangles[previous].vertices.index[1] = from;
      triangles[previous].circle = predicates::CircleCoefficients::make(
          previous_x, previous_y, previous_lift, from_x, from_y, from_lift);
      facing = previous_side >= 0.0 && from_side < 0.0 ? previous : facing;
    } else {
      first = id;
      first_x = from_x;
      first_y = from_y;
      first_lift = from_lift;
    }
    previous = id;
    previous_side = from_side;
    previous_x = from_x;
    previous_y = from_y;
    previous_lift = from_lift;
  } while (pending_top != pending);
  assert(fan == slots_end);  // f + 2 edges took the f cavity slots and two new ones
  // The last triangle ends where the first starts.
  Triangle& last = triangles[previous];
  const Triangle& first_triangle = triangles[first];
  last.corner[1] = first_triangle.corner[0];
  last.across[0] = handle(first, 1);
  triangles[previous].vertices.index[1] = triangles[first].vertices.index[0];
  triangles[first].across[1] = handle(previous, 0);
  triangles[previous].circle = predicates::CircleCoefficients::make(
      previous_x, previous_y, previous_lift, first_x, first_y, first_lift);
  facing = previous_side >= 0.0 && first_x * ahead_y - first_y * ahead_x < 0.0 ? previous : facing;
  if (facing < 0) {
    // No finite wedge holds the next point (p is on the hull, or the last point): any finite one.
    for (const std::int32_t* s = slots; s != slots_end; ++s) {
      const TriangleVertices& v = triangles[*s].vertices;
      if ((v.index[0] | v.index[1]) >= 0) {
        facing = *s;
        break;
      }
    }
  }
  last_triangle_ = facing;
  if (!cell_triangle_.empty()) cell_triangle_[cells[p]] = facing;
}

template void TriangulationCore::triangulate<PlanarGeometry>(const PlanarGeometry&);
template void TriangulationCore::triangulate<PeriodicGeometry>(const PeriodicGeometry&);

}  // namespace shearcell::delaunay_detail
