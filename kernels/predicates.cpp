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
#include <limits>
#include <span>
#include <vector>

namespace shearcell::predicates {
namespace {

using Expansion = std::vector<double>;

constexpr double kSplitter = 0x1p27 + 1.0;  // Dekker's split into two 26-bit halves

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
  // Room for the expansions of well-scaled inputs, so steady use never reallocates.
  Workspace() {
    for (Expansion* e : {&merged,     &scaled,   &accumulated, &compress_scratch,
                         &product1,   &product2, &adx,         &ady,
                         &bdx,        &bdy,      &cdx,         &cdy,
                         &bc,         &ca,       &ab,          &lift,
                         &term_a,     &term_b,   &term_c,      &partial,
                         &determinant}) {
      e->reserve(256);
    }
  }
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
double leading(const Expansion& e) {
  return e.empty() ? 0.0 : e.back();
}

}  // namespace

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

StaticBounds static_bounds(double extent, double coordinate_error) {
  // Shewchuk's stage-A bounds hold with the computed permanent replaced by any upper bound on it:
  // each product of two differences is at most extent^2, so the orient2d permanent is at most
  // 2 extent^2 and the incircle one (three lifts of 2 extent^2 times sums of 2 extent^2) at most
  // 12 extent^4. The coordinate-error terms are those of the widened dynamic filters with
  // m = extent.
  const double m = extent;
  const double delta = 2.0 * coordinate_error;
  const double q = 4.0 * delta * m + 2.0 * delta * delta;
  StaticBounds bounds;
  bounds.orient = (kOrientErrorBound * 2.0 * m * m + q) * kBoundSlack;
  bounds.incircle =
      (kIncircleErrorBound * 12.0 * (m * m) * (m * m) + 12.0 * m * m * q + 3.0 * q * q) *
      kBoundSlack;
  // See CircleCoefficients: gamma_11 times 12 m^4, the coordinate-error term, and the underflow
  // term. Beyond m = 2^200 a product could overflow on the way to a finite bound, so nothing is
  // certified there (every test goes to the exact stage).
  constexpr double kCircleErrorBound = (11.0 + 122.0 * kUnitRoundoff) * kUnitRoundoff;
  bounds.circle = (kCircleErrorBound * 12.0 * (m * m) * (m * m) + 12.0 * m * m * q + 3.0 * q * q +
                   0x1p-1070 * std::max(1.0, m * m)) *
                  kBoundSlack;
  if (!(m <= 0x1p200 && delta <= 0x1p200)) bounds.circle = std::numeric_limits<double>::infinity();
  return bounds;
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

}  // namespace shearcell::predicates
