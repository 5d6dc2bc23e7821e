// Exact predicates: compared with an independent exact evaluation (integer arithmetic on the
// inputs scaled to integers) on near-degenerate families where plain double arithmetic gets the
// sign wrong, plus sign symmetries and exact zeros.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "kernels/predicates.h"

namespace shearcell {
namespace {

using predicates::incircle;
using predicates::orient2d;

__extension__ using Wide = __int128;  // GCC/Clang extension, for the reference only

// A signed integer of any size: value = sum limbs[i] 2^(30 i). After normalize() every limb but
// the last is in [0, 2^30) and the last is in (-2^30, 2^30) and non-zero.
class ExactInteger {
 public:
  /// x * 2^scale_exponent, which must be an integer.
  static ExactInteger from_double(double x, int scale_exponent) {
    ExactInteger r;
    if (x == 0.0) return r;
    int exponent;
    const double fraction = std::frexp(x, &exponent);
    auto mantissa = static_cast<std::int64_t>(std::ldexp(fraction, 53));
    int shift = exponent - 53 + scale_exponent;
    while (shift < 0) {
      EXPECT_EQ(mantissa % 2, 0) << "not an integer at this scale";
      mantissa /= 2;
      ++shift;
    }
    r.limbs_.assign(static_cast<std::size_t>(shift / kBits) + 1, 0);
    const Wide shifted = static_cast<Wide>(mantissa) << (shift % kBits);
    r.limbs_[shift / kBits] = static_cast<std::int64_t>(shifted % kBase);
    r.limbs_.push_back(static_cast<std::int64_t>(shifted / kBase % kBase));
    r.limbs_.push_back(static_cast<std::int64_t>(shifted / kBase / kBase));
    r.normalize();
    return r;
  }
  friend ExactInteger operator+(const ExactInteger& a, const ExactInteger& b) {
    ExactInteger r;
    r.limbs_.assign(std::max(a.limbs_.size(), b.limbs_.size()), 0);
    for (std::size_t i = 0; i < a.limbs_.size(); ++i) r.limbs_[i] += a.limbs_[i];
    for (std::size_t i = 0; i < b.limbs_.size(); ++i) r.limbs_[i] += b.limbs_[i];
    r.normalize();
    return r;
  }
  friend ExactInteger operator-(const ExactInteger& a, const ExactInteger& b) {
    ExactInteger negative = b;
    for (std::int64_t& limb : negative.limbs_) limb = -limb;
    return a + negative;
  }
  friend ExactInteger operator*(const ExactInteger& a, const ExactInteger& b) {
    ExactInteger r;
    if (a.limbs_.empty() || b.limbs_.empty()) return r;
    std::vector<Wide> wide(a.limbs_.size() + b.limbs_.size() + 1, 0);
    for (std::size_t i = 0; i < a.limbs_.size(); ++i) {
      for (std::size_t j = 0; j < b.limbs_.size(); ++j) {
        wide[i + j] += static_cast<Wide>(a.limbs_[i]) * b.limbs_[j];
      }
    }
    for (std::size_t i = 0; i + 1 < wide.size(); ++i) {  // carry in 128 bits before narrowing
      Wide carry = wide[i] / kBase;
      if (wide[i] - carry * kBase < 0) --carry;
      wide[i] -= carry * kBase;
      wide[i + 1] += carry;
    }
    for (const Wide w : wide) r.limbs_.push_back(static_cast<std::int64_t>(w));
    r.normalize();
    return r;
  }
  int sign() const { return limbs_.empty() ? 0 : (limbs_.back() > 0 ? 1 : -1); }

 private:
  static constexpr int kBits = 30;
  static constexpr std::int64_t kBase = std::int64_t{1} << kBits;
  void normalize() {
    for (std::size_t i = 0; i < limbs_.size(); ++i) {
      std::int64_t carry = limbs_[i] / kBase;
      if (limbs_[i] - carry * kBase < 0) --carry;  // floor division
      if (i + 1 == limbs_.size()) {
        if (carry == 0 || carry == -1) break;  // the top limb keeps the sign
        limbs_.push_back(0);
      }
      limbs_[i] -= carry * kBase;
      limbs_[i + 1] += carry;
    }
    // A top limb of -1 over a lower limb l stands for l - 2^30: fold it down.
    while (limbs_.size() >= 2 && limbs_.back() == -1) {
      limbs_.pop_back();
      limbs_.back() -= kBase;
    }
    while (!limbs_.empty() && limbs_.back() == 0) limbs_.pop_back();
  }
  std::vector<std::int64_t> limbs_;
};

// Every coordinate below is a multiple of 2^-kScale.
constexpr int kScale = 120;

ExactInteger exact(double v) {
  return ExactInteger::from_double(v, kScale);
}

int reference_orient(Point2 a, Point2 b, Point2 c) {
  return ((exact(a.x) - exact(c.x)) * (exact(b.y) - exact(c.y)) -
          (exact(a.y) - exact(c.y)) * (exact(b.x) - exact(c.x)))
      .sign();
}

int reference_incircle(Point2 a, Point2 b, Point2 c, Point2 d) {
  const ExactInteger adx = exact(a.x) - exact(d.x), ady = exact(a.y) - exact(d.y);
  const ExactInteger bdx = exact(b.x) - exact(d.x), bdy = exact(b.y) - exact(d.y);
  const ExactInteger cdx = exact(c.x) - exact(d.x), cdy = exact(c.y) - exact(d.y);
  return ((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy) +
          (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy) +
          (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady))
      .sign();
}

int sign(double v) {
  return (v > 0.0) - (v < 0.0);
}

// Plain double evaluations, for showing that the families below defeat them.
int naive_orient(Point2 a, Point2 b, Point2 c) {
  return sign((a.x - c.x) * (b.y - c.y) - (a.y - c.y) * (b.x - c.x));
}
int naive_incircle(Point2 a, Point2 b, Point2 c, Point2 d) {
  const double adx = a.x - d.x, ady = a.y - d.y, bdx = b.x - d.x, bdy = b.y - d.y;
  const double cdx = c.x - d.x, cdy = c.y - d.y;
  return sign((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy) +
              (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy) +
              (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady));
}

TEST(Predicates, ExactIntegerReferenceAgreesWithSmallIntegers) {
  const auto v = [](double x) { return ExactInteger::from_double(x, 0); };
  EXPECT_EQ((v(3) * v(-7) + v(21)).sign(), 0);
  EXPECT_EQ((v(3) * v(-7) + v(20)).sign(), -1);
  EXPECT_EQ((v(0x1p40) * v(0x1p40) - v(0x1p80) + v(1)).sign(), 1);
  EXPECT_EQ((v(-0x1p62) * v(0x1p62) * v(3) + v(0x1p125) + v(0x1p124)).sign(), 0);
  EXPECT_EQ((v(-1) - v(0x1p31)).sign(), -1);
}

// Shewchuk's figure: a walks over a 256 x 256 grid of ulps near the line through b and c.
TEST(Predicates, Orient2dExactNearACollinearLine) {
  const Point2 b{12.0, 12.0}, c{24.0, 24.0};
  int naive_wrong = 0, zeros = 0;
  for (int i = 0; i < 256; ++i) {
    for (int j = 0; j < 256; ++j) {
      const Point2 a{0.5 + i * 0x1p-53, 0.5 + j * 0x1p-53};
      const int expected = reference_orient(a, b, c);
      ASSERT_EQ(sign(orient2d(a, b, c)), expected) << i << " " << j;
      naive_wrong += naive_orient(a, b, c) != expected;
      zeros += expected == 0;
    }
  }
  EXPECT_GT(naive_wrong, 1000);  // the family is hard: plain doubles fail often
  EXPECT_EQ(zeros, 256);         // exactly the diagonal i == j is collinear
}

// d walks over a grid of ulps around a point of the circle through a, b, c (centre (12.5, 0.5),
// radius 12); the differences a - d round, so plain doubles lose d's last bits.
TEST(Predicates, IncircleExactNearACocircularPoint) {
  const Point2 a{24.5, 0.5}, b{12.5, 12.5}, c{12.5, -11.5};
  int naive_wrong = 0, zeros = 0, inside = 0;
  for (int i = -64; i < 64; ++i) {
    for (int j = -64; j < 64; ++j) {
      const Point2 d{0.5 + i * 0x1p-53, 0.5 + j * 0x1p-53};
      const int expected = reference_incircle(a, b, c, d);
      ASSERT_EQ(sign(incircle(a, b, c, d)), expected) << i << " " << j;
      naive_wrong += naive_incircle(a, b, c, d) != expected;
      zeros += expected == 0;
      inside += expected > 0;
    }
  }
  EXPECT_GT(naive_wrong, 1000);
  // Near its leftmost point the circle is x = 0.5 + y^2 / 24: only d itself is on it, and every
  // step to the right is inside.
  EXPECT_EQ(zeros, 1);
  EXPECT_EQ(inside, 63 * 128);
}

TEST(Predicates, ExactZerosOnDegenerateInputs) {
  EXPECT_EQ(orient2d({0, 0}, {1, 1}, {2, 2}), 0.0);
  EXPECT_EQ(orient2d({1e15, 3}, {1e15 + 2, 3}, {-7e15, 3}), 0.0);
  EXPECT_EQ(orient2d({0.1, 0.1}, {0.1, 0.1}, {5, 7}), 0.0);
  // Unit square and a lattice circle x^2 + y^2 = 25.
  EXPECT_EQ(incircle({0, 0}, {1, 0}, {1, 1}, {0, 1}), 0.0);
  EXPECT_EQ(incircle({5, 0}, {3, 4}, {-4, 3}, {0, -5}), 0.0);
  EXPECT_EQ(incircle({1e9 + 5, 7}, {1e9 + 3, 11}, {1e9 - 4, 10}, {1e9, 2}), 0.0);
  EXPECT_GT(incircle({0, 0}, {1, 0}, {0, 1}, {0.25, 0.25}), 0.0);
  EXPECT_LT(incircle({0, 0}, {1, 0}, {0, 1}, {2, 2}), 0.0);
  EXPECT_LT(incircle({0, 0}, {0, 1}, {1, 0}, {0.25, 0.25}), 0.0);  // clockwise reverses the sign
}

TEST(Predicates, SignSymmetries) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
  std::uniform_int_distribution<int> ulps(-3, 3);
  for (int trial = 0; trial < 20000; ++trial) {
    // Half the trials are exactly or nearly degenerate: d on a lattice circle, nudged by ulps.
    Point2 a{coordinate(rng), coordinate(rng)}, b{coordinate(rng), coordinate(rng)};
    Point2 c{coordinate(rng), coordinate(rng)}, d{coordinate(rng), coordinate(rng)};
    if (trial % 2 == 1) {
      a = {0.5, 0.0};
      b = {0.3, 0.4};
      c = {-0.4, -0.3};
      d = {0.0 + ulps(rng) * 0x1p-60, 0.5 + ulps(rng) * 0x1p-53};
    }
    const int o = sign(orient2d(a, b, c));
    EXPECT_EQ(sign(orient2d(b, c, a)), o);
    EXPECT_EQ(sign(orient2d(b, a, c)), -o);
    EXPECT_EQ(sign(orient2d(c, b, a)), -o);
    const int s = sign(incircle(a, b, c, d));
    EXPECT_EQ(sign(incircle(b, c, a, d)), s);
    EXPECT_EQ(sign(incircle(b, a, c, d)), -s);
    EXPECT_EQ(sign(incircle(a, c, b, d)), -s);
    // Any point of the four may be the tested one: swapping d with a reverses the sign.
    EXPECT_EQ(sign(incircle(d, b, c, a)), -s);
    if (trial % 2 == 1) {
      EXPECT_EQ(s, reference_incircle(a, b, c, d));
    }
  }
}

// Periodic images x + i L + j offset, whose rounded coordinates lose the low bits.
TEST(Predicates, SumPointExactOnTranslatedPoints) {
  const Point2 lattice_u{10.1, 0.0}, lattice_w{3.737, 9.7};
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> image(-2, 2);
  std::uniform_int_distribution<int> ulps(-8, 8);
  int undecided = 0, trials = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // Three images near a line (or four near a circle) built from grains that, translated
    // exactly, are degenerate: a grain and the same grain translated are collinear with a third
    // point halfway.
    const Point2 grain{1.25 + ulps(rng) * 0x1p-52, 2.5 + ulps(rng) * 0x1p-51};
    const int i = image(rng), j = image(rng);
    if (i == 0 && j == 0) continue;
    const predicates::SumPoint a = predicates::translated_point(grain, 0, 0, lattice_u, lattice_w);
    const predicates::SumPoint b = predicates::translated_point(grain, i, j, lattice_u, lattice_w);
    const predicates::SumPoint c = predicates::translated_point(
        grain, 2 * i, 2 * j, lattice_u, lattice_w);  // on the line through a and b
    const auto value = [](const std::array<double, 5>& terms) {
      ExactInteger sum;
      for (const double t : terms) sum = sum + exact(t);
      return sum;
    };
    const int expected = ((value(a.x) - value(c.x)) * (value(b.y) - value(c.y)) -
                          (value(a.y) - value(c.y)) * (value(b.x) - value(c.x)))
                             .sign();
    EXPECT_EQ(expected, 0);
    EXPECT_EQ(predicates::orient2d_sign(a, b, c), expected);
    // The rounded points, within the stated error of the exact ones.
    const auto rounded = [](const predicates::SumPoint& s) {
      return Point2{s.x[0] + s.x[1] + s.x[3], s.y[0] + s.y[1] + s.y[3]};
    };
    double error = 0.0;
    for (const predicates::SumPoint* s : {&a, &b, &c}) {
      const Point2 r = rounded(*s);
      error = std::max(error, predicates::rounding_error_bound(*s, r));
      EXPECT_LE((value(s->x) - exact(r.x) - exact(error)).sign(), 0);
      EXPECT_GE((value(s->x) - exact(r.x) + exact(error)).sign(), 0);
    }
    const int filtered =
        predicates::orient2d_sign_filtered(rounded(a), rounded(b), rounded(c), error);
    EXPECT_TRUE(filtered == 0 || filtered == expected);
    undecided += filtered == 0;
    // Perturb c by one ulp off the line: the exact stage must see it, the filter may not.
    predicates::SumPoint c_off = c;
    c_off.y[0] += 0x1p-51;
    const int off_sign = predicates::orient2d_sign(a, b, c_off);
    const int off_expected = ((value(a.x) - value(c_off.x)) * (value(b.y) - value(c_off.y)) -
                              (value(a.y) - value(c_off.y)) * (value(b.x) - value(c_off.x)))
                                 .sign();
    EXPECT_EQ(off_sign, off_expected);
    EXPECT_NE(off_expected, 0);
    ++trials;
  }
  EXPECT_EQ(undecided, trials);  // an exactly collinear case can never pass the filter
}

TEST(Predicates, SumPointIncircleOfTranslatedCocircularPoints) {
  // A lattice circle x^2 + y^2 = 25 drawn around a grain, then the whole picture translated by a
  // lattice vector: still exactly cocircular, though every rounded coordinate is off.
  const Point2 lattice_u{10.1, 0.0}, lattice_w{3.737, 9.7};
  const Point2 offsets[4] = {{5, 0}, {3, 4}, {-4, 3}, {0, -5}};
  const Point2 centre{0.25 + 0x1p-50, 0.75 + 0x1p-49};
  predicates::SumPoint p[4];
  Point2 rounded[4];
  double error = 0.0;
  for (int k = 0; k < 4; ++k) {
    // The offsets are exact only before translation, so put them into the first term.
    const Point2 local{centre.x + offsets[k].x, centre.y + offsets[k].y};
    ASSERT_EQ(local.x - centre.x, offsets[k].x);
    p[k] = predicates::translated_point(local, 1, -1, lattice_u, lattice_w);
    rounded[k] = {local.x + lattice_u.x - lattice_w.x, local.y - lattice_w.y};
    error = std::max(error, predicates::rounding_error_bound(p[k], rounded[k]));
  }
  EXPECT_GT(error, 0.0);
  // The local points are exactly cocircular only if the centre's sums were exact; check with the
  // reference rather than assume.
  const auto value = [](const std::array<double, 5>& terms) {
    ExactInteger sum;
    for (const double t : terms) sum = sum + exact(t);
    return sum;
  };
  const ExactInteger adx = value(p[0].x) - value(p[3].x), ady = value(p[0].y) - value(p[3].y);
  const ExactInteger bdx = value(p[1].x) - value(p[3].x), bdy = value(p[1].y) - value(p[3].y);
  const ExactInteger cdx = value(p[2].x) - value(p[3].x), cdy = value(p[2].y) - value(p[3].y);
  const int expected = ((adx * adx + ady * ady) * (bdx * cdy - cdx * bdy) +
                        (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy) +
                        (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady))
                           .sign();
  EXPECT_EQ(predicates::incircle_sign(p[0], p[1], p[2], p[3]), expected);
  const int filtered =
      predicates::incircle_sign_filtered(rounded[0], rounded[1], rounded[2], rounded[3], error);
  EXPECT_TRUE(filtered == 0 || filtered == expected);
  if (expected == 0) {
    EXPECT_EQ(filtered, 0);
  }
}

// The prepared circle test as the triangulation runs it (apex c, the static bound for `extent`):
// the certified sign, or 0 when the filter leaves the case to the exact stage.
int circle_filter(Point2 a, Point2 b, Point2 c, Point2 d, double extent) {
  using predicates::CircleCoefficients;
  const double bx = a.x - c.x, by = a.y - c.y, cx = b.x - c.x, cy = b.y - c.y;
  const CircleCoefficients circle = CircleCoefficients::make(
      bx, by, CircleCoefficients::lift(bx, by), cx, cy, CircleCoefficients::lift(cx, cy));
  const double s = circle.test(c, d);
  const double bound = predicates::static_bounds(extent, 0.0).circle;
  return s > bound ? 1 : (s < -bound ? -1 : 0);
}

// The largest coordinate difference among the points, rounded up, as the triangulation takes it.
double extent_of(const std::vector<Point2>& points) {
  double lo_x = points[0].x, hi_x = lo_x, lo_y = points[0].y, hi_y = lo_y;
  for (const Point2 p : points) {
    lo_x = std::min(lo_x, p.x);
    hi_x = std::max(hi_x, p.x);
    lo_y = std::min(lo_y, p.y);
    hi_y = std::max(hi_y, p.y);
  }
  return std::nextafter(std::max(hi_x - lo_x, hi_y - lo_y), INFINITY);
}

// Checks the filter on (a, b, c, d) with each corner as the apex: wherever it decides, the sign is
// the exact one. Counts the decided cases.
struct FilterCount {
  long decided = 0, total = 0;
};
void expect_filter_agrees(Point2 a, Point2 b, Point2 c, Point2 d, double extent, int expected,
                          FilterCount& count) {
  const Point2 rotations[3][3] = {{a, b, c}, {b, c, a}, {c, a, b}};
  for (const auto& r : rotations) {
    const int s = circle_filter(r[0], r[1], r[2], d, extent);
    ++count.total;
    if (s == 0) continue;
    ++count.decided;
    ASSERT_EQ(s, expected) << a.x << " " << a.y << " | " << b.x << " " << b.y << " | " << c.x << " "
                           << c.y << " | " << d.x << " " << d.y;
  }
}

TEST(Predicates, CircleFilterMatchesTheDeterminantOnEasyCases) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  FilterCount count;
  for (int trial = 0; trial < 20000; ++trial) {
    Point2 a{u(rng), u(rng)}, b{u(rng), u(rng)};
    const Point2 c{u(rng), u(rng)}, d{u(rng), u(rng)};
    const double turn = orient2d(a, b, c);
    if (turn == 0.0) continue;
    if (turn < 0.0) std::swap(a, b);
    ASSERT_NO_FATAL_FAILURE(
        expect_filter_agrees(a, b, c, d, 1.0, sign(incircle(a, b, c, d)), count));
  }
  // Random points are nearly always decided: the filter earns its place.
  EXPECT_GT(count.decided, count.total * 999 / 1000);
}

// The ulp grid of Incircle.ExactNearACocircularPoint: d walks around a point of the circle.
TEST(Predicates, CircleFilterExactNearACocircularPoint) {
  const Point2 a{24.5, 0.5}, b{12.5, 12.5}, c{12.5, -11.5};
  FilterCount count;
  for (int i = -64; i < 64; ++i) {
    for (int j = -64; j < 64; ++j) {
      const Point2 d{0.5 + i * 0x1p-53, 0.5 + j * 0x1p-53};
      const int expected = reference_incircle(a, b, c, d);
      ASSERT_NO_FATAL_FAILURE(expect_filter_agrees(a, b, c, d, 24.0, expected, count));
    }
  }
  EXPECT_LT(count.decided, count.total);  // the family is hard: the filter must abstain
}

// Four points on a circle, each coordinate moved 0-4 ulps off it, for small and large circles far
// from and near the origin, and tiny and huge scales (powers of two, so that the exact sign of the
// unscaled points is the reference even where the scaled ones leave the exact stage's domain).
TEST(Predicates, CircleFilterPointsAFewUlpsOffACircle) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI);
  std::uniform_int_distribution<int> ulps(-4, 4);
  const auto nudge = [&](double v) {
    for (int k = ulps(rng); k != 0; k += k > 0 ? -1 : 1) {
      v = std::nextafter(v, k > 0 ? INFINITY : -INFINITY);
    }
    return v;
  };
  const double offsets[] = {0.0, 1e6, -3.25e7};
  const double radii[] = {1e-3, 1.0, 1e3};
  const double scales[] = {0x1p-600, 0x1p-200, 1.0, 0x1p150, 0x1p300};
  FilterCount count;
  long decided_at_scale[5] = {};
  for (const double offset : offsets) {
    for (const double radius : radii) {
      for (int trial = 0; trial < 3000; ++trial) {
        Point2 p[4];
        for (Point2& q : p) {
          const double t = angle(rng);
          q = {nudge(offset + radius * std::cos(t)),
               nudge(offset + 0.5 * radius + radius * std::sin(t))};
        }
        const double turn = orient2d(p[0], p[1], p[2]);
        if (turn == 0.0) continue;
        if (turn < 0.0) std::swap(p[0], p[1]);
        const int expected = sign(incircle(p[0], p[1], p[2], p[3]));
        for (int k = 0; k < 5; ++k) {
          Point2 s[4];
          for (int m = 0; m < 4; ++m) s[m] = {p[m].x * scales[k], p[m].y * scales[k]};
          const double extent = extent_of({s[0], s[1], s[2], s[3]});
          const long before = count.decided;
          ASSERT_NO_FATAL_FAILURE(
              expect_filter_agrees(s[0], s[1], s[2], s[3], extent, expected, count));
          decided_at_scale[k] += count.decided - before;
        }
      }
    }
  }
  EXPECT_GT(count.decided, 0);
  EXPECT_LT(count.decided, count.total / 2);  // the family is hard: mostly left to the exact stage
  EXPECT_EQ(decided_at_scale[4], 0);          // beyond 2^200 nothing is certified
  EXPECT_GT(decided_at_scale[1], 0);
  EXPECT_GT(decided_at_scale[3], 0);
}

// Every quadruple of a small square lattice, near the origin and far from it: the filter never
// certifies an exact tie (four corners of a rectangle) and agrees everywhere else.
TEST(Predicates, CircleFilterSquareLatticeQuadruples) {
  for (const double offset : {0.0, 1e6 + 0.5, 0x1p52}) {
    std::vector<Point2> lattice;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) lattice.push_back({offset + i, offset - j});
    }
    const double extent = extent_of(lattice);
    FilterCount count;
    for (const Point2 a : lattice) {
      for (const Point2 b : lattice) {
        for (const Point2 c : lattice) {
          if (orient2d(a, b, c) <= 0.0) continue;
          for (const Point2 d : lattice) {
            const int expected = sign(incircle(a, b, c, d));
            ASSERT_NO_FATAL_FAILURE(expect_filter_agrees(a, b, c, d, extent, expected, count));
          }
        }
      }
    }
    EXPECT_GT(count.decided, 0);
  }
}

// The infinite vertex's NaN corners make every coefficient, and so the test, NaN: never decided.
TEST(Predicates, CircleFilterNanCornersAreNeverDecided) {
  const Point2 nowhere{NAN, NAN}, a{0.0, 0.0}, b{1.0, 0.0}, q{0.2, 0.3};
  EXPECT_EQ(circle_filter(nowhere, a, b, q, 1.0), 0);
  EXPECT_EQ(circle_filter(a, nowhere, b, q, 1.0), 0);
  EXPECT_EQ(circle_filter(a, b, nowhere, q, 1.0), 0);
}

}  // namespace
}  // namespace shearcell
