#include "src/analysis/delaunay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace shearcell {

using delaunay_detail::kInfinite;
using delaunay_detail::PeriodicKey;
using delaunay_detail::reserve_with_headroom;

namespace {

// After a frame has filled a vector by push_back, leave it room for a slightly larger next frame.
template <class Vector>
void keep_headroom(Vector& v) {
  if (v.capacity() < v.size() + v.size() / 8 + 16) v.reserve(v.size() + v.size() / 4 + 16);
}

// The rounding error of s = fl(a + b): a + b = s + error exactly (Knuth's two-sum). No products,
// so floating-point contraction cannot touch it.
double sum_error(double a, double b, double s) {
  const double b_virtual = s - a;
  const double a_virtual = s - b_virtual;
  return (a - a_virtual) + (b - b_virtual);
}

// The first margin, in mean grain spacings; dense packings need about 1.5, the Poisson worst case
// of a large frame about 3.5.
constexpr double kInitialMarginSpacings = 2.5;
// The next frame starts from this multiple of the extent the last one needed.
constexpr double kMarginHeadroom = 1.25;

}  // namespace

void Delaunay2D::triangulate(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) throw std::invalid_argument("Delaunay2D: x and y differ in length");
  if (x.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 4)) {
    throw std::invalid_argument("Delaunay2D: too many points");
  }
  const std::size_t n = x.size();
  reserve_with_headroom(input_, n);
  input_.resize(n);
  Point2 lower{0.0, 0.0}, upper{0.0, 0.0};
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      throw std::invalid_argument("Delaunay2D: point " + std::to_string(i) + " is not finite");
    }
    input_[i] = {x[i], y[i]};
    if (i == 0) lower = upper = input_[i];
    lower = {std::min(lower.x, x[i]), std::min(lower.y, y[i])};
    upper = {std::max(upper.x, x[i]), std::max(upper.y, y[i])};
  }
  sorter_.sort(input_, lower, upper, order_);
  reserve_with_headroom(core_.points, n);
  reserve_with_headroom(core_.keys, n);
  core_.points.resize(n);
  core_.keys.resize(n);
  reserve_with_headroom(core_.cells, n);
  core_.cells.resize(n);
  core_.cell_count = sorter_.cell_count();
  for (std::size_t s = 0; s < n; ++s) {
    core_.points[s] = input_[order_[s]];
    core_.keys[s] = order_[s];  // ties break by input index, whatever the insertion order
    core_.cells[s] = sorter_.cell_of(order_[s]);
  }
  const double extent = std::nextafter(std::max(upper.x - lower.x, upper.y - lower.y),
                                       std::numeric_limits<double>::infinity());
  core_.triangulate(
      delaunay_detail::PlanarGeometry{core_.points.data(), predicates::static_bounds(extent, 0.0)});

  const std::size_t triangle_count = core_.triangle_count();
  reserve_with_headroom(compact_index_, triangle_count);
  compact_index_.resize(triangle_count);
  std::int32_t finite = 0;
  for (std::size_t t = 0; t < triangle_count; ++t) {
    compact_index_[t] = core_.is_infinite(static_cast<std::int32_t>(t)) ? -1 : finite++;
  }
  reserve_with_headroom(triangles_, static_cast<std::size_t>(finite));
  reserve_with_headroom(neighbors_, static_cast<std::size_t>(finite));
  triangles_.resize(finite);
  neighbors_.resize(finite);
  for (std::int32_t t = 0; t < static_cast<std::int32_t>(triangle_count); ++t) {
    const std::int32_t q = compact_index_[t];
    if (q < 0) continue;
    for (int k = 0; k < 3; ++k) {
      triangles_[q][k] = order_[core_.vertex(t, k)];
      neighbors_[q][k] = compact_index_[core_.neighbor(t, k)];
    }
  }
  duplicates_.clear();
  for (std::size_t d = 0; d < core_.duplicates.size(); ++d) {
    duplicates_.push_back({order_[core_.duplicates[d]], order_[core_.duplicate_of[d]]});
  }
}

const PeriodicTriangulation& PeriodicDelaunay::triangulate(std::span<const double> x,
                                                           std::span<const double> y,
                                                           const LeesEdwardsBox& box) {
  load_grains(x, y, box);
  triangulate_loaded(box);
  repair_.invalidate();
  result_from_repair_ = false;
  return result_;
}

bool PeriodicDelaunay::update(std::span<const double> x, std::span<const double> y,
                              const LeesEdwardsBox& box) {
  load_grains(x, y, box);
  result_from_repair_ = true;
  if (repair_.ready() && repair_.grain_count() == grains_.size() &&
      repair_.repair(grains_, box, result_)) {
    return false;
  }
  triangulate_loaded(box);
  const std::span<const std::array<std::int32_t, 3>> extended = extended_triangles_;
  rebuilt_corners_.resize(extended.size());
  rebuilt_slots_.resize(extended.size());
  for (std::size_t t = 0; t < extended.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const PeriodicImage& image = extended_images_[extended[t][k]];
      rebuilt_corners_[t][k] = {image.grain, image.i, image.j};
      // A kept neighbour keeps the core's vertex order, so the core's slot holds; a neighbour
      // reached through a translate (resolve_neighbor) is looked up by the repair.
      const std::int32_t core_triangle = kept_[t];
      const bool kept_as_is = kept_index_[core_.neighbor(core_triangle, k)] >= 0;
      rebuilt_slots_[t][k] =
          kept_as_is ? static_cast<std::int8_t>(core_.neighbor_slot(core_triangle, k)) : -1;
    }
  }
  repair_.reset(rebuilt_corners_, result_.neighbors, rebuilt_slots_, grains_, box);
  return true;
}

PeriodicImage PeriodicDelaunay::corner(std::size_t t, int k) const {
  if (result_from_repair_ && repair_.ready()) {
    const delaunay_detail::FlipRepair::Corner c = repair_.corner(t, k);
    return {c.grain, c.i, c.j};
  }
  return extended_images_[extended_triangles_[t][k]];
}

void PeriodicDelaunay::load_grains(std::span<const double> x, std::span<const double> y,
                                   const LeesEdwardsBox& box) {
  if (x.size() != y.size()) {
    throw std::invalid_argument("PeriodicDelaunay: x and y differ in length");
  }
  // Triangle and vertex indices of the extended set are int32.
  if (x.empty() ||
      x.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 8)) {
    throw std::invalid_argument("PeriodicDelaunay: the number of grains is out of range");
  }
  const double length = box.length, height = box.height;
  if (!(length > 0.0) || !(height > 0.0) || !std::isfinite(length) || !std::isfinite(height) ||
      !std::isfinite(box.offset)) {
    throw std::invalid_argument("PeriodicDelaunay: the box must have finite positive sides");
  }
  const std::size_t grain_count = x.size();
  reserve_with_headroom(grains_, grain_count);
  grains_.resize(grain_count);
  for (std::size_t g = 0; g < grain_count; ++g) {
    if (!(x[g] >= 0.0 && x[g] <= length && y[g] >= 0.0 && y[g] <= height)) {
      throw std::invalid_argument("PeriodicDelaunay: grain " + std::to_string(g) +
                                  " lies outside the cell [0, L] x [0, H]");
    }
    grains_[g] = {x[g], y[g]};
  }
}

void PeriodicDelaunay::triangulate_loaded(const LeesEdwardsBox& box) {
  const double length = box.length, height = box.height;
  const std::size_t grain_count = grains_.size();
  if (!(next_margin_ > 0.0)) {
    next_margin_ = kInitialMarginSpacings * std::sqrt(length * height / grain_count);
  }
  double margin = next_margin_;
  const double largest_margin = 4.0 * std::max(length, height);
  for (attempts_ = 1;; ++attempts_) {
    build_extended_set(box, margin);
    const std::size_t n = extended_points_.size();
    sorter_.sort(extended_points_, {-margin, -margin}, {length + margin, height + margin}, order_);
    reserve_with_headroom(core_.points, n);
    reserve_with_headroom(core_.keys, n);
    core_.points.resize(n);
    core_.keys.resize(n);
    reserve_with_headroom(vertex_of_grain_, grain_count);
    vertex_of_grain_.resize(grain_count);
    reserve_with_headroom(core_.cells, n);
    core_.cells.resize(n);
    core_.cell_count = sorter_.cell_count();
    for (std::size_t s = 0; s < n; ++s) {
      core_.points[s] = extended_points_[order_[s]];
      core_.keys[s] = extended_keys_[order_[s]];
      core_.cells[s] = sorter_.cell_of(order_[s]);
      if (order_[s] < static_cast<std::int32_t>(grain_count)) {
        vertex_of_grain_[order_[s]] = static_cast<std::int32_t>(s);
      }
    }
    // Every rounded coordinate lies in [-m, L + m] x [-m, H + m].
    const double point_extent = std::nextafter(std::max(length, height) + 2.0 * margin,
                                               std::numeric_limits<double>::infinity());
    const delaunay_detail::PeriodicGeometry geometry{
        core_.points.data(),
        core_.keys.data(),
        grains_.data(),
        {length, 0.0},
        {box.offset, height},
        coordinate_error_,
        predicates::static_bounds(point_extent, coordinate_error_)};
    core_.triangulate(geometry);
    if (!core_.duplicates.empty()) {
      const std::int64_t a = core_.keys[core_.duplicates[0]];
      const std::int64_t b = core_.keys[core_.duplicate_of[0]];
      throw std::invalid_argument(
          "PeriodicDelaunay: grains " + std::to_string(PeriodicKey::grain(a)) + " and " +
          std::to_string(PeriodicKey::grain(b)) + " coincide (as periodic images)");
    }
    const double extent = classify(box);
    // Slack for the rounding of circumcentres and of ghost coordinates.
    const double tolerance = 1e-9 * (length + height + extent) + 4.0 * coordinate_error_;
    if (extent + tolerance < margin) {
      margin_used_ = margin;
      next_margin_ = kMarginHeadroom * extent + tolerance;
      break;
    }
    const double grown = std::isfinite(extent)
                             ? std::max(1.5 * margin, kMarginHeadroom * extent + tolerance)
                             : 2.0 * margin;
    if (!(grown <= largest_margin)) {
      throw std::runtime_error(
          "PeriodicDelaunay: no ghost margin up to 4 cell sides makes the triangulation sound");
    }
    margin = grown;
  }
  extract();
  keep_headroom(extended_points_);
  keep_headroom(extended_keys_);
}

void PeriodicDelaunay::build_extended_set(const LeesEdwardsBox& box, double margin) {
  const double length = box.length, height = box.height, offset = box.offset;
  const auto grain_count = static_cast<std::int32_t>(grains_.size());
  // Room for the ghosts too, from their expected number (the grains' density times the area of
  // the ghost layer, with a quarter spare), so a first frame does not grow these vectors by copies.
  const double layer = (length + 2.0 * margin) * (height + 2.0 * margin) / (length * height) - 1.0;
  const double ghosts = std::min(1.25 * layer * grain_count, 64.0 * grain_count) + 64.0;
  reserve_with_headroom(extended_points_, grain_count + static_cast<std::size_t>(ghosts));
  reserve_with_headroom(extended_keys_, grain_count + static_cast<std::size_t>(ghosts));
  extended_points_.resize(grain_count);
  extended_keys_.resize(grain_count);
  for (std::int32_t g = 0; g < grain_count; ++g) {
    extended_points_[g] = grains_[g];
    extended_keys_[g] = PeriodicKey::make(g, 0, 0);
  }
  // Every image grain + i (L, 0) + j (offset, H) whose rounded position falls in
  // [-m, L + m) x [-m, H + m); the loops run one beyond the range and the test decides.
  coordinate_error_ = 0.0;
  // With a margin below both sides, a grain at least m inside every edge has no image in the
  // region: for j = 0 the images x -+ L fall beyond [-m, L + m), for j = -+1 so do y -+ H.
  const bool thin_margin = margin < length && margin < height;
  for (std::int32_t g = 0; g < grain_count; ++g) {
    const Point2 p = grains_[g];
    if (thin_margin && p.x >= margin && p.x < length - margin && p.y >= margin &&
        p.y < height - margin) {
      continue;
    }
    const int j_low = static_cast<int>(std::floor((-margin - p.y) / height));
    const int j_high = static_cast<int>(std::ceil((height + margin - p.y) / height));
    for (int j = j_low; j <= j_high; ++j) {
      const double shift_x = j * offset;  // exact for |j| <= 2, as is j * height
      const double gy = p.y + j * height;
      if (!(gy >= -margin && gy < height + margin)) continue;
      const double sx = p.x + shift_x;
      const int i_low = static_cast<int>(std::floor((-margin - sx) / length));
      const int i_high = static_cast<int>(std::ceil((length + margin - sx) / length));
      for (int i = i_low; i <= i_high; ++i) {
        if (i == 0 && j == 0) continue;
        const double gx = sx + i * length;
        if (!(gx >= -margin && gx < length + margin)) continue;
        if (std::abs(i) > PeriodicKey::kMaxImage || std::abs(j) > PeriodicKey::kMaxImage) {
          throw std::runtime_error("PeriodicDelaunay: ghost image index out of range");
        }
        extended_points_.push_back({gx, gy});
        extended_keys_.push_back(PeriodicKey::make(g, i, j));
        double error;
        if (std::abs(i) <= 2 && std::abs(j) <= 2) {
          // The products are exact; only the two sums round.
          const double error_x =
              std::abs(sum_error(p.x, shift_x, sx)) + std::abs(sum_error(sx, i * length, gx));
          const double error_y = std::abs(sum_error(p.y, j * height, gy));
          error = std::max(error_x, error_y) * (1.0 + 0x1p-50);
        } else {
          error = predicates::rounding_error_bound(
              predicates::translated_point(p, i, j, {length, 0.0}, {offset, height}), {gx, gy});
        }
        coordinate_error_ = std::max(coordinate_error_, error);
      }
    }
  }
}

double PeriodicDelaunay::classify(const LeesEdwardsBox& box) {
  // One pass over the triangles that both proves the frame sound and picks the triangles to keep.
  //
  // Soundness: how far beyond the cell the circumdisks of the triangles with a real vertex reach.
  // Such a triangle whose disk stays inside the ghost region is empty of every periodic image,
  // hence a Delaunay triangle of the infinite periodic set; if all of them are, the star of every
  // real grain is its true periodic star.
  //
  // Kept: the triangles whose lowest (grain, j, i) vertex is real, one per periodic triangle when
  // the frame is sound (extract() checks their number). An unsound frame is redone, so what this
  // pass recorded for it is discarded.
  const double length = box.length, height = box.height;
  const auto triangle_count = static_cast<std::int32_t>(core_.triangle_count());
  reserve_with_headroom(kept_index_, static_cast<std::size_t>(triangle_count));
  kept_index_.resize(triangle_count);
  reserve_with_headroom(kept_, static_cast<std::size_t>(triangle_count));
  kept_.resize(triangle_count);
  // Per vertex, the last triangle seen with it, for find_around_grain(): stored for every vertex,
  // real or not, because three plain stores cost less than choosing.
  reserve_with_headroom(triangle_of_vertex_, core_.points.size());
  triangle_of_vertex_.resize(core_.points.size());
  const std::int64_t* const keys = core_.keys.data();
  std::int32_t* const triangle_of_vertex = triangle_of_vertex_.data();
  std::int32_t* const kept_index = kept_index_.data();
  std::int32_t* const kept = kept_.data();
  std::int32_t kept_count = 0;
  double extent = 0.0;
  for (std::int32_t t = 0; t < triangle_count; ++t) {
    const std::int32_t v0 = core_.vertex(t, 0), v1 = core_.vertex(t, 1), v2 = core_.vertex(t, 2);
    if ((v0 | v1 | v2) < 0) {
      // Through infinity: never kept; with a real vertex the ghost layer is too thin to close
      // that grain's star.
      kept_index[t] = -1;
      for (const std::int32_t v : {v0, v1, v2}) {
        if (v != kInfinite && PeriodicKey::is_real(keys[v])) {
          return std::numeric_limits<double>::infinity();
        }
      }
      continue;
    }
    triangle_of_vertex[v0] = t;
    triangle_of_vertex[v1] = t;
    triangle_of_vertex[v2] = t;
    const std::int64_t k0 = keys[v0], k1 = keys[v1], k2 = keys[v2];
    const bool keep = PeriodicKey::is_real(std::min({k0, k1, k2}));
    kept_index[t] = keep ? kept_count : -1;
    kept[kept_count] = t;
    kept_count += keep;
    if (!(PeriodicKey::is_real(k0) || PeriodicKey::is_real(k1) || PeriodicKey::is_real(k2))) {
      continue;
    }
    const Point2 a = core_.corner(t, 0), b = core_.corner(t, 1), c = core_.corner(t, 2);
    const double bx = b.x - a.x, by = b.y - a.y, cx = c.x - a.x, cy = c.y - a.y;
    const double twice_area = 2.0 * (bx * cy - by * cx);
    if (!(twice_area > 0.0)) return std::numeric_limits<double>::infinity();
    const double b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
    const double inverse = 1.0 / twice_area;
    const double ux = (cy * b2 - by * c2) * inverse;
    const double uy = (bx * c2 - cx * b2) * inverse;
    const double radius2 = ux * ux + uy * uy;
    const double centre_x = a.x + ux, centre_y = a.y + uy;
    // Most disks lie inside the cell, where they cannot raise the extent above 0: the square root
    // is taken only for those that reach an edge.
    const double room =
        std::min(std::min(centre_x, length - centre_x), std::min(centre_y, height - centre_y));
    if (room > 0.0 && room * room > radius2 * (1.0 + 1e-12)) continue;
    extent = std::max(extent, std::sqrt(radius2) - room);
  }
  kept_.resize(kept_count);
  return extent;
}

template <class Matches>
std::int32_t PeriodicDelaunay::find_around_grain(std::int32_t grain, const Matches& matches) const {
  // Turn around the real point of `grain`; its star is complete (the soundness check covers it).
  const std::int32_t centre = vertex_of_grain_[grain];
  const std::int32_t first = triangle_of_vertex_[centre];
  std::int32_t t = first;
  do {
    if (matches(t)) return t;
    int k = 0;
    while (core_.vertex(t, k) != centre) ++k;
    t = core_.neighbor(t, (k + 2) % 3);  // across edge (centre, next vertex)
  } while (t != first);
  throw std::logic_error("PeriodicDelaunay: a periodic neighbour is missing from a grain's star");
}

std::int32_t PeriodicDelaunay::resolve_neighbor(std::int32_t t, int k) const {
  // The triangle across edge k of kept triangle t is some translate of a kept triangle; find that
  // translate's kept copy through the star of a real grain, where DT(ghost set) is sound.
  const auto& keys = core_.keys;
  const auto key_of = [&](std::int32_t c, int m) {
    const std::int32_t v = core_.vertex(c, m);
    return v == kInfinite ? std::int64_t{-1} : keys[v];
  };
  std::int32_t across = core_.neighbor(t, k);
  const bool touches_real =
      !core_.is_infinite(across) &&
      (PeriodicKey::is_real(key_of(across, 0)) || PeriodicKey::is_real(key_of(across, 1)) ||
       PeriodicKey::is_real(key_of(across, 2)));
  if (!touches_real) {
    // Neither end of the shared edge is real (else `across` would touch it): translate the edge so
    // that its first end is, and find the triangle on its far side (it holds the edge reversed).
    const std::int64_t a = key_of(t, (k + 1) % 3), b = key_of(t, (k + 2) % 3);
    const std::int64_t shift = PeriodicKey::shift_to_real(a);
    const std::int64_t real_a = a + shift, shifted_b = b + shift;
    across = find_around_grain(PeriodicKey::grain(real_a), [&](std::int32_t c) {
      for (int m = 0; m < 3; ++m) {
        if (key_of(c, m) == shifted_b && key_of(c, (m + 1) % 3) == real_a) return true;
      }
      return false;
    });
  }
  const std::int64_t lowest = std::min({key_of(across, 0), key_of(across, 1), key_of(across, 2)});
  std::int32_t kept = across;
  if (!PeriodicKey::is_real(lowest)) {
    const std::int64_t shift = PeriodicKey::shift_to_real(lowest);
    const std::array<std::int64_t, 3> wanted = {
        key_of(across, 0) + shift, key_of(across, 1) + shift, key_of(across, 2) + shift};
    kept = find_around_grain(PeriodicKey::grain(lowest), [&](std::int32_t c) {
      for (const std::int64_t w : wanted) {
        if (w != key_of(c, 0) && w != key_of(c, 1) && w != key_of(c, 2)) return false;
      }
      return true;
    });
  }
  const std::int32_t index = kept_index_[kept];
  if (index < 0) throw std::logic_error("PeriodicDelaunay: a neighbour's kept copy is missing");
  return index;
}

void PeriodicDelaunay::extract() {
  const std::int64_t* const keys = core_.keys.data();
  const std::int32_t* const kept_index = kept_index_.data();
  const std::size_t grain_count = grains_.size();
  // Euler on the torus: V - E + F = 0 with 3F = 2E. Sound stars make every periodic triangle
  // appear with its lowest vertex real, so anything else is a bug.
  if (kept_.size() != 2 * grain_count) {
    throw std::logic_error("PeriodicDelaunay: kept " + std::to_string(kept_.size()) +
                           " triangles, expected 2N = " + std::to_string(2 * grain_count));
  }
  reserve_with_headroom(result_.triangles, kept_.size());
  reserve_with_headroom(result_.neighbors, kept_.size());
  reserve_with_headroom(extended_triangles_, kept_.size());
  result_.triangles.resize(kept_.size());
  result_.neighbors.resize(kept_.size());
  extended_triangles_.resize(kept_.size());
  // Two passes: the plain lookups first, with the edges whose neighbour is not kept noted without
  // a branch; then those few (edges leaving the cell) resolved through a grain's star.
  const std::int32_t* const order = order_.data();
  const std::int32_t* const kept = kept_.data();
  std::array<std::int32_t, 3>* const triangles = result_.triangles.data();
  std::array<std::int32_t, 3>* const extended = extended_triangles_.data();
  std::array<std::int32_t, 3>* const neighbors = result_.neighbors.data();
  reserve_with_headroom(unresolved_, 3 * kept_.size());
  unresolved_.resize(3 * kept_.size());
  std::int32_t* const unresolved = unresolved_.data();
  std::size_t unresolved_count = 0;
  for (std::size_t q = 0; q < kept_.size(); ++q) {
    const std::int32_t t = kept[q];
    for (int k = 0; k < 3; ++k) {
      const std::int32_t v = core_.vertex(t, k);
      triangles[q][k] = PeriodicKey::grain(keys[v]);
      extended[q][k] = order[v];
      const std::int32_t neighbor = kept_index[core_.neighbor(t, k)];
      neighbors[q][k] = neighbor;
      unresolved[unresolved_count] = static_cast<std::int32_t>(3 * q + k);
      unresolved_count += neighbor < 0;
    }
  }
  for (std::size_t u = 0; u < unresolved_count; ++u) {
    const std::size_t q = unresolved[u] / 3;
    const int k = unresolved[u] % 3;
    neighbors[q][k] = resolve_neighbor(kept[q], k);
  }
  reserve_with_headroom(extended_images_, extended_keys_.size());
  extended_images_.resize(extended_keys_.size());
  for (std::size_t e = 0; e < extended_keys_.size(); ++e) {
    const std::int64_t key = extended_keys_[e];
    extended_images_[e] = {PeriodicKey::grain(key), PeriodicKey::i(key), PeriodicKey::j(key)};
  }
}

}  // namespace shearcell
