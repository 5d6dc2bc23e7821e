// Exact predicates: floating-point filter, then expansion arithmetic (see predicates.h).
//
// An expansion is a sum of doubles ordered by increasing magnitude whose binary digits do not
// overlap; its sign is the sign of its last (largest) component. Zero components are dropped, so
// the empty expansion is zero. Expansions live in std::vector buffers owned by one thread-local
// workspace: the exact stage is rare, and after its first use it allocates nothing.
#include "kernels/predicates.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace shearcell::predicates {
namespace {

using Expansion = std::vector<double>;

constexpr double kEpsilon = 0x1p-53;          // unit roundoff of round-to-nearest
constexpr double kSplitter = 0x1p27 + 1.0;    // Dekker's split into two 26-bit halves
constexpr double kOrientBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;    // Shewchuk's ccwerrboundA
constexpr double kIncircleBound = (10.0 + 96.0 * kEpsilon) * kEpsilon;  // Shewchuk's iccerrboundA
// The widened filters add a coordinate-error term computed in floating point; this relative slack
// covers the rounding of the bound's own few dozen operations.
constexpr double kBoundSlack = 1.0 + 0x1p-40;

// a + b = sum + error exactly (Knuth).
inline void two_sum(double a, double b, double& sum, double& error) {
  sum = a + b;
  const double b_virtual = sum - a;
  const double a_virtual = sum - b_virtual;
  error = (a - a_virtual) + (b - b_virtual);
}

// As two_sum, valid when |a| >= |b| (Dekker).
inline void fast_two_sum(double a, double b, double& sum, double& error) {
  sum = a + b;
  error = b - (sum - a);
}

// a - b = difference + error exactly.
inline void two_diff(double a, double b, double& difference, double& error) {
  difference = a - b;
  const double b_virtual = a - difference;
  const double a_virtual = difference + b_virtual;
  error = (a - a_virtual) + (b_virtual - b);
}

// a = high + low with both halves fitting in 26 bits, so their products are exact.
inline void split(double a, double& high, double& low) {
  const double scaled = kSplitter * a;
  const double big = scaled - a;
  high = scaled - big;
  low = a - high;
}

// a * b = product + error exactly (Dekker's two-product, without FMA).
inline void two_product(double a, double b, double& product, double& error) {
  product = a * b;
  double a_high, a_low, b_high, b_low;
  split(a, a_high, a_low);
  split(b, b_high, b_low);
  const double error1 = product - a_high * b_high;
  const double error2 = error1 - a_low * b_high;
  const double error3 = error2 - a_high * b_low;
  error = a_low * b_low - error3;
}

int sign_of(const Expansion& e) {
  if (e.empty()) return 0;
  return e.back() > 0.0 ? 1 : -1;
}

// The scratch expansions of one thread; grown on first use, then reused.
struct Workspace {
  Expansion merged, scaled, accumulated, compress_scratch;
  Expansion product1, product2;
  Expansion adx, ady, bdx, bdy, cdx, cdy;
  Expansion bc, ca, ab, lift, term_a, term_b, term_c, partial, determinant;
};

Workspace& workspace() {
  thread_local Workspace w;
  return w;
}

// Shewchuk's compress: the same value in as few components as possible (a nonadjacent expansion).
void compress(Expansion& e, Expansion& scratch) {
  const std::ptrdiff_t size = static_cast<std::ptrdiff_t>(e.size());
  if (size <= 1) return;
  scratch.resize(e.size());
  std::ptrdiff_t bottom = size - 1;
  double q = e[bottom];
  for (std::ptrdiff_t i = size - 2; i >= 0; --i) {
    double q_new, small;
    fast_two_sum(q, e[i], q_new, small);
    if (small != 0.0) {
      scratch[bottom--] = q_new;
      q = small;
    } else {
      q = q_new;
    }
  }
  std::size_t top = 0;
  for (std::ptrdiff_t i = bottom + 1; i < size; ++i) {
    double q_new, small;
    fast_two_sum(scratch[i], q, q_new, small);
    if (small != 0.0) e[top++] = small;
    q = q_new;
  }
  if (q != 0.0) e[top++] = q;
  e.resize(top);
}

// sum = e + f (Shewchuk's fast expansion sum with zero elimination: merge by magnitude, then one
// pass of two-sums).
void add(const Expansion& e, const Expansion& f, Expansion& sum, Workspace& w) {
  if (e.empty() || f.empty()) {
    sum = e.empty() ? f : e;
    return;
  }
  w.merged.resize(e.size() + f.size());
  std::merge(e.begin(), e.end(), f.begin(), f.end(), w.merged.begin(),
             [](double a, double b) { return std::abs(a) < std::abs(b); });
  sum.clear();
  double q, error;
  fast_two_sum(w.merged[1], w.merged[0], q, error);
  if (error != 0.0) sum.push_back(error);
  for (std::size_t i = 2; i < w.merged.size(); ++i) {
    double q_new;
    two_sum(q, w.merged[i], q_new, error);
    if (error != 0.0) sum.push_back(error);
    q = q_new;
  }
  if (q != 0.0) sum.push_back(q);
}

// product = e * b (Shewchuk's scale expansion with zero elimination).
void scale(const Expansion& e, double b, Expansion& product) {
  product.clear();
  if (e.empty() || b == 0.0) return;
  double q, error;
  two_product(e[0], b, q, error);
  if (error != 0.0) product.push_back(error);
  for (std::size_t i = 1; i < e.size(); ++i) {
    double high, low, sum;
    two_product(e[i], b, high, low);
    two_sum(q, low, sum, error);
    if (error != 0.0) product.push_back(error);
    fast_two_sum(high, sum, q, error);
    if (error != 0.0) product.push_back(error);
  }
  if (q != 0.0) product.push_back(q);
}

// product = e * f, compressed.
void multiply(const Expansion& e, const Expansion& f, Expansion& product, Workspace& w) {
  product.clear();
  if (e.empty() || f.empty()) return;
  scale(e, f[0], product);
  for (std::size_t i = 1; i < f.size(); ++i) {
    scale(e, f[i], w.scaled);
    add(product, w.scaled, w.accumulated, w);
    product.swap(w.accumulated);
  }
  compress(product, w.compress_scratch);
}

void negate(Expansion& e) {
  for (double& component : e) component = -component;
}

// result = a * b - c * d
void cross(const Expansion& a, const Expansion& b, const Expansion& c, const Expansion& d,
           Expansion& result, Workspace& w) {
  multiply(a, b, w.product1, w);
  multiply(c, d, w.product2, w);
  negate(w.product2);
  add(w.product1, w.product2, result, w);
}

// result = a * a + b * b
void square_sum(const Expansion& a, const Expansion& b, Expansion& result, Workspace& w) {
  multiply(a, a, w.product1, w);
  multiply(b, b, w.product2, w);
  add(w.product1, w.product2, result, w);
}

// The exact difference a - b of two doubles as an expansion.
void difference(double a, double b, Expansion& result) {
  result.clear();
  double high, low;
  two_diff(a, b, high, low);
  if (low != 0.0) result.push_back(low);
  if (high != 0.0) result.push_back(high);
}

// The exact value sum(plus) - sum(minus) as a compressed expansion.
void difference_of_sums(std::span<const double> plus, std::span<const double> minus,
                        Expansion& result, Workspace& w) {
  result.clear();
  Expansion& single = w.scaled;
  for (int pass = 0; pass < 2; ++pass) {
    for (const double term : pass == 0 ? plus : minus) {
      if (term == 0.0) continue;
      single.assign(1, pass == 0 ? term : -term);
      add(result, single, w.accumulated, w);
      result.swap(w.accumulated);
    }
  }
  compress(result, w.compress_scratch);
}

// orient2d's determinant from the exact differences a - c and b - c.
const Expansion& orient_determinant(Workspace& w) {
  cross(w.adx, w.bdy, w.ady, w.bdx, w.determinant, w);
  return w.determinant;
}

// incircle's determinant from the exact differences a - d, b - d, c - d.
const Expansion& incircle_determinant(Workspace& w) {
  cross(w.bdx, w.cdy, w.cdx, w.bdy, w.bc, w);
  cross(w.cdx, w.ady, w.adx, w.cdy, w.ca, w);
  cross(w.adx, w.bdy, w.bdx, w.ady, w.ab, w);
  square_sum(w.adx, w.ady, w.lift, w);
  multiply(w.lift, w.bc, w.term_a, w);
  square_sum(w.bdx, w.bdy, w.lift, w);
  multiply(w.lift, w.ca, w.term_b, w);
  square_sum(w.cdx, w.cdy, w.lift, w);
  multiply(w.lift, w.ab, w.term_c, w);
  add(w.term_a, w.term_b, w.partial, w);
  add(w.partial, w.term_c, w.determinant, w);
  return w.determinant;
}

// The largest component: exact sign, magnitude within an ulp or so of the determinant.
double leading(const Expansion& e) { return e.empty() ? 0.0 : e.back(); }

double orient2d_exact(Point2 a, Point2 b, Point2 c) {
  Workspace& w = workspace();
  difference(a.x, c.x, w.adx);
  difference(a.y, c.y, w.ady);
  difference(b.x, c.x, w.bdx);
  difference(b.y, c.y, w.bdy);
  return leading(orient_determinant(w));
}

double incircle_exact(Point2 a, Point2 b, Point2 c, Point2 d) {
  Workspace& w = workspace();
  difference(a.x, d.x, w.adx);
  difference(a.y, d.y, w.ady);
  difference(b.x, d.x, w.bdx);
  difference(b.y, d.y, w.bdy);
  difference(c.x, d.x, w.cdx);
  difference(c.y, d.y, w.cdy);
  return leading(incircle_determinant(w));
}

}  // namespace

double orient2d(Point2 a, Point2 b, Point2 c) {
  const double left = (a.x - c.x) * (b.y - c.y);
  const double right = (a.y - c.y) * (b.x - c.x);
  const double determinant = left - right;
  const double bound = kOrientBound * (std::abs(left) + std::abs(right));
  if (determinant > bound || -determinant > bound) return determinant;
  return orient2d_exact(a, b, c);
}

double incircle(Point2 a, Point2 b, Point2 c, Point2 d) {
  const double adx = a.x - d.x, ady = a.y - d.y;
  const double bdx = b.x - d.x, bdy = b.y - d.y;
  const double cdx = c.x - d.x, cdy = c.y - d.y;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  const double determinant =
      alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
  const double permanent = (std::abs(bdxcdy) + std::abs(cdxbdy)) * alift +
                           (std::abs(cdxady) + std::abs(adxcdy)) * blift +
                           (std::abs(adxbdy) + std::abs(bdxady)) * clift;
  const double bound = kIncircleBound * permanent;
  if (determinant > bound || -determinant > bound) return determinant;
  return incircle_exact(a, b, c, d);
}

SumPoint translated_point(Point2 p, int i, int j, Point2 u, Point2 w) {
  SumPoint s{};
  s.x[0] = p.x;
  s.y[0] = p.y;
  two_product(static_cast<double>(i), u.x, s.x[1], s.x[2]);
  two_product(static_cast<double>(j), w.x, s.x[3], s.x[4]);
  two_product(static_cast<double>(i), u.y, s.y[1], s.y[2]);
  two_product(static_cast<double>(j), w.y, s.y[3], s.y[4]);
  return s;
}

double rounding_error_bound(const SumPoint& exact, Point2 rounded) {
  Workspace& w = workspace();
  double bound = 0.0;
  for (int axis = 0; axis < 2; ++axis) {
    const double approximation = axis == 0 ? rounded.x : rounded.y;
    difference_of_sums(axis == 0 ? std::span<const double>(exact.x) : exact.y,
                       std::span<const double>(&approximation, 1), w.determinant, w);
    double magnitude = 0.0;
    for (const double component : w.determinant) magnitude += std::abs(component);
    bound = std::max(bound, magnitude * kBoundSlack);
  }
  return bound;
}

int orient2d_sign(const SumPoint& a, const SumPoint& b, const SumPoint& c) {
  Workspace& w = workspace();
  difference_of_sums(a.x, c.x, w.adx, w);
  difference_of_sums(a.y, c.y, w.ady, w);
  difference_of_sums(b.x, c.x, w.bdx, w);
  difference_of_sums(b.y, c.y, w.bdy, w);
  return sign_of(orient_determinant(w));
}

int incircle_sign(const SumPoint& a, const SumPoint& b, const SumPoint& c, const SumPoint& d) {
  Workspace& w = workspace();
  difference_of_sums(a.x, d.x, w.adx, w);
  difference_of_sums(a.y, d.y, w.ady, w);
  difference_of_sums(b.x, d.x, w.bdx, w);
  difference_of_sums(b.y, d.y, w.bdy, w);
  difference_of_sums(c.x, d.x, w.cdx, w);
  difference_of_sums(c.y, d.y, w.cdy, w);
  return sign_of(incircle_determinant(w));
}

// The widened bounds: each exact coordinate difference is within delta = 2 * coordinate_error of
// the one formed from the given points, and every difference is at most m in magnitude.
//  orient2d  = ax by - ay bx:            moves by at most 4 delta m + 2 delta^2 =: q.
//  incircle  = sum of lift * cross:      lift and cross each move by at most q and are each at
//                                         most 2 m^2, so each of the three terms moves by at most
//                                         4 m^2 q + q^2.
int orient2d_sign_filtered(Point2 a, Point2 b, Point2 c, double coordinate_error) {
  const double acx = a.x - c.x, acy = a.y - c.y;
  const double bcx = b.x - c.x, bcy = b.y - c.y;
  const double left = acx * bcy;
  const double right = acy * bcx;
  const double determinant = left - right;
  const double delta = 2.0 * coordinate_error;
  const double m = std::max(std::max(std::abs(acx), std::abs(acy)),
                            std::max(std::abs(bcx), std::abs(bcy)));
  const double coordinate_term = 4.0 * delta * m + 2.0 * delta * delta;
  const double bound =
      (kOrientBound * (std::abs(left) + std::abs(right)) + coordinate_term) * kBoundSlack;
  if (determinant > bound) return 1;
  if (-determinant > bound) return -1;
  return 0;
}

int incircle_sign_filtered(Point2 a, Point2 b, Point2 c, Point2 d, double coordinate_error) {
  const double adx = a.x - d.x, ady = a.y - d.y;
  const double bdx = b.x - d.x, bdy = b.y - d.y;
  const double cdx = c.x - d.x, cdy = c.y - d.y;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double alift = adx * adx + ady * ady;
  const double blift = bdx * bdx + bdy * bdy;
  const double clift = cdx * cdx + cdy * cdy;
  const double determinant =
      alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
  const double permanent = (std::abs(bdxcdy) + std::abs(cdxbdy)) * alift +
                           (std::abs(cdxady) + std::abs(adxcdy)) * blift +
                           (std::abs(adxbdy) + std::abs(bdxady)) * clift;
  const double delta = 2.0 * coordinate_error;
  const double m = std::max(
      std::max(std::max(std::abs(adx), std::abs(ady)), std::max(std::abs(bdx), std::abs(bdy))),
      std::max(std::abs(cdx), std::abs(cdy)));
  const double q = 4.0 * delta * m + 2.0 * delta * delta;
  const double coordinate_term = 12.0 * m * m * q + 3.0 * q * q;
  const double bound = (kIncircleBound * permanent + coordinate_term) * kBoundSlack;
  if (determinant > bound) return 1;
  if (-determinant > bound) return -1;
  return 0;
}

}  // namespace shearcell::predicates
