#include "src/analysis/delaunay_repair.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <stdexcept>

#include "src/analysis/delaunay_core.h"

namespace shearcell::delaunay_detail {
namespace {

constexpr int next(int k) {
  return k == 2 ? 0 : k + 1;
}
constexpr int previous(int k) {
  return k == 0 ? 2 : k - 1;
}

// Shifts beyond this many cells are not kept: the products i L and j offset are then exact (a
// multiple of at most 2), which the coordinate error bound below relies on.
constexpr int kLargestShift = 2;

// A repair that needs more flips than this many per grain has met something no frame of a moving
// packing produces; the caller's rebuild is then the cheaper path.
constexpr std::size_t kFlipsPerGrain = 8;

bool shift_in_range(int s) {
  return std::abs(s) <= kLargestShift;
}

}  // namespace

void FlipRepair::reset(std::span<const std::array<Corner, 3>> corners,
                       const std::vector<std::array<std::int32_t, 3>>& neighbors,
                       std::span<const std::array<std::int8_t, 3>> slots,
                       std::span<const Point2> grains, const LeesEdwardsBox& box) {
  ready_ = false;
  const std::size_t count = corners.size();
  triangles_.resize(count);
  for (std::size_t t = 0; t < count; ++t) {
    for (int k = 0; k < 3; ++k) {
      const Corner& c = corners[t][k];
      if (!shift_in_range(c.i) || !shift_in_range(c.j)) return;  // never repaired: rebuilt
      triangles_[t].grain[k] = c.grain;
      triangles_[t].i[k] = static_cast<std::int8_t>(c.i);
      triangles_[t].j[k] = static_cast<std::int8_t>(c.j);
    }
  }
  // The slot of each edge in its neighbour: the edge b -> c of t is c -> b there, glued by one
  // translation (the same for both ends).
  for (std::size_t t = 0; t < count; ++t) {
    Triangle& tri = triangles_[t];
    for (int k = 0; k < 3; ++k) {
      const std::int32_t u = neighbors[t][k];
      if (slots[t][k] >= 0) {
        tri.across[k] = 4 * u + slots[t][k];
        continue;
      }
      const Triangle& other = triangles_[u];
      const int b = next(k), c = previous(k);
      int found = -1;
      for (int m = 0; m < 3 && found < 0; ++m) {
        const int ob = previous(m), oc = next(m);
        if (other.grain[ob] != tri.grain[b] || other.grain[oc] != tri.grain[c]) continue;
        if (neighbors[u][m] != static_cast<std::int32_t>(t)) continue;
        if (tri.i[b] - other.i[ob] != tri.i[c] - other.i[oc] ||
            tri.j[b] - other.j[ob] != tri.j[c] - other.j[oc]) {
          continue;
        }
        found = m;
      }
      if (found < 0) {
        throw std::logic_error(
            "FlipRepair: a rebuilt triangle's neighbour does not share its edge");
      }
      tri.across[k] = 4 * u + found;
    }
  }
  previous_.assign(grains.begin(), grains.end());
  previous_offset_ = box.offset;
  box_ = box;
  wrap_a_.resize(grains.size());
  wrap_b_.resize(grains.size());
  flips_ = 0;
  ready_ = true;
}

bool FlipRepair::filterable(std::initializer_list<Image> images) {
  // Beyond kLargestShift the products i L and j offset may round, which coordinate_error_ does
  // not cover: such tests go to the exact stage directly.
  for (const Image& v : images) {
    if (!shift_in_range(v.i) || !shift_in_range(v.j)) return false;
  }
  return true;
}

Point2 FlipRepair::position(const Image& v) const {
  const Point2 g = grains_[v.grain];
  if ((v.i | v.j) == 0) return g;
  // The same operations as the bound in repair() assumes: (x + j offset) + i L, y + j H.
  return {(g.x + v.j * box_.offset) + v.i * box_.length, g.y + v.j * box_.height};
}

int FlipRepair::orient(const Image& a, const Image& b, const Image& c) const {
  const bool shifted = (a.i | a.j | b.i | b.j | c.i | c.j) != 0;
  const Point2 pa = position(a), pb = position(b), pc = position(c);
  const int s = filterable({a, b, c}) ? predicates::orient2d_sign_filtered(
                                            pa, pb, pc, shifted ? coordinate_error_ : 0.0)
                                      : 0;
  if (s != 0) return s;
  if (!shifted) {
    const double d = predicates::orient2d(pa, pb, pc);
    return (d > 0.0) - (d < 0.0);
  }
  const Point2 u{box_.length, 0.0}, w{box_.offset, box_.height};
  return predicates::orient2d_sign(predicates::translated_point(grains_[a.grain], a.i, a.j, u, w),
                                   predicates::translated_point(grains_[b.grain], b.i, b.j, u, w),
                                   predicates::translated_point(grains_[c.grain], c.i, c.j, u, w));
}

int FlipRepair::incircle(const Image& a, const Image& b, const Image& c, const Image& d) const {
  const bool shifted = (a.i | a.j | b.i | b.j | c.i | c.j | d.i | d.j) != 0;
  const Point2 pa = position(a), pb = position(b), pc = position(c), pd = position(d);
  const int s = filterable({a, b, c, d}) ? predicates::incircle_sign_filtered(
                                               pa, pb, pc, pd, shifted ? coordinate_error_ : 0.0)
                                         : 0;
  if (s != 0) return s;
  if (!shifted) {
    const double v = predicates::incircle(pa, pb, pc, pd);
    return (v > 0.0) - (v < 0.0);
  }
  const Point2 u{box_.length, 0.0}, w{box_.offset, box_.height};
  return predicates::incircle_sign(predicates::translated_point(grains_[a.grain], a.i, a.j, u, w),
                                   predicates::translated_point(grains_[b.grain], b.i, b.j, u, w),
                                   predicates::translated_point(grains_[c.grain], c.i, c.j, u, w),
                                   predicates::translated_point(grains_[d.grain], d.i, d.j, u, w));
}

int FlipRepair::tie_break(const Image& a, const Image& b, const Image& c, const Image& d) const {
  // The rule of TriangulationCore::tie_break, on the same keys: d is on the circle of (a, b, c);
  // raising the lift of the point of largest key first, its cofactor decides.
  const std::int64_t key_a = PeriodicKey::make(a.grain, a.i, a.j);
  const std::int64_t key_b = PeriodicKey::make(b.grain, b.i, b.j);
  const std::int64_t key_c = PeriodicKey::make(c.grain, c.i, c.j);
  const std::int64_t key_d = PeriodicKey::make(d.grain, d.i, d.j);
  std::array<std::pair<std::int64_t, int>, 4> order = {
      {{key_a, 0}, {key_b, 1}, {key_c, 2}, {key_d, 3}}};
  std::sort(order.begin(), order.end(), [](const auto& l, const auto& r) { return l > r; });
  for (const auto& [key, which] : order) {
    int cofactor;
    if (which == 0) {
      cofactor = orient(d, b, c);
    } else if (which == 1) {
      cofactor = orient(d, c, a);
    } else if (which == 2) {
      cofactor = orient(d, a, b);
    } else {
      cofactor = -orient(a, b, c);
    }
    if (cofactor != 0) return cofactor;
  }
  return -1;  // unreachable for a non-degenerate triangle (a, b, c)
}

void FlipRepair::normalize(Triangle& tri) const {
  // The corner of smallest (grain, j, i) becomes the real grain.
  int lowest = 0;
  std::int64_t lowest_key = PeriodicKey::make(tri.grain[0], tri.i[0], tri.j[0]);
  for (int k = 1; k < 3; ++k) {
    const std::int64_t key = PeriodicKey::make(tri.grain[k], tri.i[k], tri.j[k]);
    if (key < lowest_key) {
      lowest_key = key;
      lowest = k;
    }
  }
  // Image shifts are small signed integers, not characters.
  // NOLINTNEXTLINE(bugprone-signed-char-misuse)
  const int di = tri.i[lowest], dj = tri.j[lowest];
  if ((di | dj) == 0) return;
  for (int k = 0; k < 3; ++k) {
    tri.i[k] = static_cast<std::int8_t>(tri.i[k] - di);
    tri.j[k] = static_cast<std::int8_t>(tri.j[k] - dj);
  }
}

double FlipRepair::prepare(std::int32_t t) {
  const Triangle& tri = triangles_[t];
  const Point2 p0 = position({tri.grain[0], tri.i[0], tri.j[0]});
  const Point2 p1 = position({tri.grain[1], tri.i[1], tri.j[1]});
  const Point2 apex = position({tri.grain[2], tri.i[2], tri.j[2]});
  // The operations of TriangulationCore::circle_of.
  const double bx = p0.x - apex.x, by = p0.y - apex.y;
  const double cx = p1.x - apex.x, cy = p1.y - apex.y;
  circles_[t] = {apex, predicates::CircleCoefficients::make(
                           bx, by, predicates::CircleCoefficients::lift(bx, by), cx, cy,
                           predicates::CircleCoefficients::lift(cx, cy))};
  const double ex = std::max({std::abs(bx), std::abs(cx), std::abs(p1.x - p0.x)});
  const double ey = std::max({std::abs(by), std::abs(cy), std::abs(p1.y - p0.y)});
  return std::max(ex, ey);
}

void FlipRepair::widen_bounds(double triangle_extent) {
  if (triangle_extent <= triangle_extent_) return;
  triangle_extent_ = triangle_extent;
  // The computed differences are within a rounding of the exact ones.
  bounds_ = predicates::static_bounds(2.0 * triangle_extent * (1.0 + 0x1p-50), coordinate_error_);
}

bool FlipRepair::legal(std::int32_t t, int k) const {
  // Edge b -> c of t = (a, b, c), with d the far vertex of the neighbour, in t's frame.
  const Triangle& tri = triangles_[t];
  const std::int32_t handle = tri.across[k];
  const Triangle& other = triangles_[handle >> 2];
  const int m = handle & 3;
  const int b = next(k), c = previous(k), ob = previous(m);
  const int ti = tri.i[b] - other.i[ob], tj = tri.j[b] - other.j[ob];
  const Image va{tri.grain[k], tri.i[k], tri.j[k]};
  const Image vb{tri.grain[b], tri.i[b], tri.j[b]};
  const Image vc{tri.grain[c], tri.i[c], tri.j[c]};
  const Image vd{other.grain[m], other.i[m] + ti, other.j[m] + tj};
  if (filterable({vd})) {
    const Circle& circle = circles_[t];
    const double value = circle.coefficients.test(circle.apex, position(vd));
    if (value > bounds_.circle) return false;
    if (value < -bounds_.circle) return true;
  }
  const int s = incircle(va, vb, vc, vd);
  if (s != 0) return s < 0;
  return tie_break(va, vb, vc, vd) < 0;
}

bool FlipRepair::flip(std::int32_t t, int k) {
  // t = (a, b, c) with a at k, u = (d, c, b) with d at m: the diagonal b-c becomes a-d, giving
  // t = (a, b, d) and u = (d, c, a), both counter-clockwise (a, b, d, c is the quadrilateral).
  Triangle& tri = triangles_[t];
  const std::int32_t handle = tri.across[k];
  const std::int32_t u = handle >> 2;
  const int m = handle & 3;
  Triangle& other = triangles_[u];
  const int b = next(k), c = previous(k), oc = next(m), ob = previous(m);
  const std::int32_t across_ca = tri.across[b], across_ab = tri.across[c];
  const std::int32_t across_bd = other.across[oc], across_dc = other.across[ob];
  for (const std::int32_t h : {across_ca, across_ab, across_bd, across_dc}) {
    if ((h >> 2) == t || (h >> 2) == u) return false;  // a few grains: rebuilt instead
  }
  const int ti = tri.i[b] - other.i[ob], tj = tri.j[b] - other.j[ob];
  const int di = other.i[m] + ti, dj = other.j[m] + tj;
  if (!shift_in_range(di) || !shift_in_range(dj)) return false;
  const std::int32_t grain_a = tri.grain[k], grain_b = tri.grain[b], grain_c = tri.grain[c];
  const std::int32_t grain_d = other.grain[m];
  const auto shift = [](std::int8_t v) { return static_cast<int>(v); };
  const int ai = shift(tri.i[k]), aj = shift(tri.j[k]), bi = shift(tri.i[b]), bj = shift(tri.j[b]);
  const int ci = shift(tri.i[c]), cj = shift(tri.j[c]);
  const auto s8 = [](int v) { return static_cast<std::int8_t>(v); };
  tri = Triangle{{grain_a, grain_b, grain_d},
                 {across_bd, 4 * u + 1, across_ab},
                 {s8(ai), s8(bi), s8(di)},
                 {s8(aj), s8(bj), s8(dj)}};
  other = Triangle{{grain_d, grain_c, grain_a},
                   {across_ca, 4 * t + 1, across_dc},
                   {s8(di), s8(ci), s8(ai)},
                   {s8(dj), s8(cj), s8(aj)}};
  normalize(tri);
  normalize(other);
  widen_bounds(std::max(prepare(t), prepare(u)));
  triangles_[across_bd >> 2].across[across_bd & 3] = 4 * t + 0;
  triangles_[across_ab >> 2].across[across_ab & 3] = 4 * t + 2;
  triangles_[across_ca >> 2].across[across_ca & 3] = 4 * u + 0;
  triangles_[across_dc >> 2].across[across_dc & 3] = 4 * u + 2;
  pending_.push_back(4 * t + 0);
  pending_.push_back(4 * t + 2);
  pending_.push_back(4 * u + 0);
  pending_.push_back(4 * u + 2);
  ++flips_;
  return true;
}

bool FlipRepair::repair(std::span<const Point2> grains, const LeesEdwardsBox& box,
                        PeriodicTriangulation& result) {
  if (!ready_ || grains.size() != previous_.size()) return false;
  ready_ = false;  // until the repair has succeeded
  flips_ = 0;
  grains_ = grains;
  box_ = box;
  const double length = box.length, height = box.height;
  // Each image coordinate is (x + j offset) + i L or y + j H with |i|, |j| <= 2: the products are
  // exact, the sums round once each, to magnitudes below L + 2 |offset| and 3 L + 2 |offset|.
  coordinate_error_ =
      predicates::kUnitRoundoff * 4.0 * (length + height + std::abs(box.offset)) * 2.0;

  // The offset's wrap: the continuous offset is box.offset + wraps L.
  const double offset_wraps = nearest_integer((previous_offset_ - box.offset) / length);
  if (!(std::abs(offset_wraps) <= 1.0)) return false;
  const int offset_wrap = static_cast<int>(offset_wraps);

  // Each grain's wrap by the engine: the new position is the continuous one + a (L, 0) +
  // b (offset, H). (Any a, b give a sound test below; these make it pass.)
  const std::size_t grain_count = grains.size();
  const double inverse_length = 1.0 / length, inverse_height = 1.0 / height;
  bool any_wrap = offset_wrap != 0;
  for (std::size_t g = 0; g < grain_count; ++g) {
    const double b = nearest_integer((grains[g].y - previous_[g].y) * inverse_height);
    const double a =
        nearest_integer((grains[g].x - b * box.offset - previous_[g].x) * inverse_length);
    if (!(std::abs(a) <= 1.0 && std::abs(b) <= 1.0)) return false;
    wrap_a_[g] = static_cast<std::int8_t>(a);
    wrap_b_[g] = static_cast<std::int8_t>(b);
    any_wrap |= (wrap_a_[g] | wrap_b_[g]) != 0;
  }

  // New shifts and circles, then every triangle counter-clockwise and one cell of area.
  circles_.resize(triangles_.size());
  const auto triangle_count = static_cast<std::int32_t>(triangles_.size());
  double twice_area = 0.0, extent = 0.0;
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    Triangle& tri = triangles_[t];
    if (any_wrap) {
      int moved = 0;
      for (int k = 0; k < 3; ++k) {
        const std::int32_t g = tri.grain[k];
        const int di = offset_wrap * tri.j[k] - wrap_a_[g], dj = -wrap_b_[g];
        moved |= di | dj;
        tri.i[k] = static_cast<std::int8_t>(tri.i[k] + di);
        tri.j[k] = static_cast<std::int8_t>(tri.j[k] + dj);
      }
      if (moved != 0) {
        normalize(tri);
        for (int k = 0; k < 3; ++k) {
          if (!shift_in_range(tri.i[k]) || !shift_in_range(tri.j[k])) return false;
        }
      }
    }
    extent = std::max(extent, prepare(t));
    const double twice = circles_[t].coefficients.d;
    twice_area += twice;
    // A triangle that looks inverted is decided at once, so a failing repair stops early.
    if (!(twice > 0.0) &&
        orient({tri.grain[0], tri.i[0], tri.j[0]}, {tri.grain[1], tri.i[1], tri.j[1]},
               {tri.grain[2], tri.i[2], tri.j[2]}) <= 0) {
      return false;
    }
  }
  triangle_extent_ = 0.0;
  widen_bounds(extent);
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    if (circles_[t].coefficients.d > bounds_.orient) continue;
    const Triangle& tri = triangles_[t];
    if (orient({tri.grain[0], tri.i[0], tri.j[0]}, {tri.grain[1], tri.i[1], tri.j[1]},
               {tri.grain[2], tri.i[2], tri.j[2]}) <= 0) {
      return false;
    }
  }
  const double cell = length * height;
  if (!(std::abs(0.5 * twice_area - cell) < 0.5 * cell)) return false;

  // Lawson: every edge once (from the side with the smaller handle), each flip's four outer edges
  // again.
  const std::size_t flip_limit = kFlipsPerGrain * grain_count + 64;
  pending_.clear();
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    for (int k = 0; k < 3; ++k) {
      if (4 * t + k > triangles_[t].across[k] || legal(t, k)) continue;
      if (!flip(t, k)) return false;
      while (!pending_.empty()) {
        const std::int32_t h = pending_.back();
        pending_.pop_back();
        if (legal(h >> 2, h & 3)) continue;
        if (!flip(h >> 2, h & 3) || flips_ > flip_limit) return false;
      }
    }
  }

  result.triangles.resize(triangles_.size());
  result.neighbors.resize(triangles_.size());
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const Triangle& tri = triangles_[t];
    for (int k = 0; k < 3; ++k) {
      result.triangles[t][k] = tri.grain[k];
      result.neighbors[t][k] = tri.across[k] >> 2;
    }
  }
  std::copy(grains.begin(), grains.end(), previous_.begin());
  previous_offset_ = box.offset;
  ready_ = true;
  return true;
}

}  // namespace shearcell::delaunay_detail
