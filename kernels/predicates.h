#pragma once
// Exact orientation and in-circle predicates for the Delaunay triangulation.
//
// Each predicate first evaluates its determinant in plain floating point and accepts the sign when
// the result exceeds an a-priori error bound (Shewchuk's stage-A bounds, "Adaptive Precision
// Floating-Point Arithmetic and Fast Robust Geometric Predicates", 1997). Otherwise it recomputes the
// determinant exactly as a floating-point expansion (sums of non-overlapping doubles built with
// two-sum and Dekker's split two-product). The sign is then exact for every input for which no
// intermediate product overflows or underflows (coordinate differences between about 1e-140 and
// 1e140), the same domain as Shewchuk's predicates.
//
// The error-free transformations rely on every operation being rounded on its own: predicates.cpp
// is compiled with -ffp-contract=off -fno-fast-math (kernels/*.cpp), which is why nothing in this
// header is inline.
//
// Periodic images whose translated coordinates are not representable (x + offset rounds) are
// handled by the `SumPoint` variants: the exact coordinates are sums of a few doubles, the filter
// runs on the rounded coordinates with a bound widened by their rounding error, and the exact stage
// works on the sums themselves.
#include <array>

namespace shearcell {

struct Point2 {
  double x;
  double y;
};

namespace predicates {

/// Twice the signed area of triangle (a, b, c): positive when a, b, c turn counter-clockwise,
/// negative when clockwise, zero when collinear. The sign is exact; the magnitude approximate.
double orient2d(Point2 a, Point2 b, Point2 c);

/// Positive when d lies inside the circle through a, b, c (taken counter-clockwise), negative when
/// outside, zero when the four points are cocircular. The sign is exact; the magnitude approximate.
/// If a, b, c are clockwise the sign is reversed.
double incircle(Point2 a, Point2 b, Point2 c, Point2 d);

/// A point whose exact coordinates are x = sum(x), y = sum(y), the sums taken without rounding.
struct SumPoint {
  std::array<double, 5> x;
  std::array<double, 5> y;
};

/// The exact coordinates of p + i u + j w, for lattice vectors u and w (products split exactly).
SumPoint translated_point(Point2 p, int i, int j, Point2 u, Point2 w);

/// An upper bound on the distance, per coordinate, between the exact point and `rounded`.
double rounding_error_bound(const SumPoint& exact, Point2 rounded);

/// Exact sign (+1, -1, 0) of orient2d on the exact coordinates.
int orient2d_sign(const SumPoint& a, const SumPoint& b, const SumPoint& c);

/// Exact sign (+1, -1, 0) of incircle on the exact coordinates.
int incircle_sign(const SumPoint& a, const SumPoint& b, const SumPoint& c, const SumPoint& d);

/// The sign of orient2d for points known only to within `coordinate_error` per coordinate of the
/// given ones: +1 or -1 when that sign holds for every such point, 0 when the filter cannot decide
/// (the caller then evaluates the exact `SumPoint` form).
int orient2d_sign_filtered(Point2 a, Point2 b, Point2 c, double coordinate_error);

/// As `orient2d_sign_filtered`, for incircle.
int incircle_sign_filtered(Point2 a, Point2 b, Point2 c, Point2 d, double coordinate_error);

}  // namespace predicates
}  // namespace shearcell
