// A contact law is one evaluator type (kernels/contact_evaluators.h): the law below, a linear
// spring without damping or friction, is written here and nowhere else, and runs through the
// generic pair loop as it is. On two overlapping disks, inside the cell and across its
// Lees–Edwards boundary, the loop gives its analytic force, from the grain arrays and from the
// grain view alike, and the contact sums of that force; beyond contact it gives none. The
// engine's damped law, through the same harness, gives its own analytic force.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "kernels/contact_evaluators.h"
#include "kernels/grain_view.h"
#include "kernels/lees_edwards.h"
#include "kernels/pair_loop.h"
#include "src/core/aligned_vector.h"

namespace shearcell {
namespace {

/// F_n = k_n delta on contact, whatever the velocities: no dashpot, no tangential force.
struct UndampedSpringLaw {
  static constexpr bool kFriction = false;

  template <class Real>
  struct Parameters {
    Real stiffness;
    Parameters(const ContactParameters& law, double /*dt*/)
        : stiffness(Real(law.normal_stiffness)) {}
  };

  template <class Real>
  struct Evaluator {
    ContactPair<Real> pair;
    Parameters<Real> parameters;
    Evaluator(const ContactPair<Real>& p, const Parameters<Real>& c) : pair(p), parameters(c) {}
    ContactForce<Real> evaluate(Real& /*spring*/) const {
      return {parameters.stiffness * pair.overlap * pair.touching, Real(0)};
    }
  };
};

/// Disk j (radius rj, at (xj, yj), moving at (vxj, vyj)) against disk i (radius ri, at rest at
/// (xi, yi)) with dashpot coefficient eta, as the pair loop's inputs.
struct TwoDisks {
  LeesEdwardsBox box;
  double x[2], y[2], vx[2], vy[2], omega[2] = {0, 0}, radius[2];
  std::int32_t pair_i[1] = {0}, pair_j[1] = {1};
  double damping[1], contact_distance[1];
  AlignedVector<double> view = AlignedVector<double>(2 * GrainView::stride(false));

  TwoDisks(const LeesEdwardsBox& b, double xi, double yi, double ri, double xj, double yj,
           double rj, double vxj, double vyj, double eta)
      : box(b),
        x{xi, xj},
        y{yi, yj},
        vx{0.0, vxj},
        vy{0.0, vyj},
        radius{ri, rj},
        damping{eta},
        contact_distance{ri + rj} {
    store_grain_view(view.data(), 0, 2, x, y, vx, vy);
  }

  /// The force on j and the contact sums under `Law`, read from the view or from the arrays.
  template <class Law>
  PairSums force(const ContactParameters& law, bool use_view, double& fx, double& fy) const {
    PairForceInput in{x, y, vx, vy, omega, radius, pair_i, pair_j, damping};
    in.view = use_view ? view.data() : nullptr;
    in.contact_distance = contact_distance;
    const PairForceOutput out{&fx, &fy, nullptr, nullptr};
    return compute_pair_forces<Law, double, true>(box, law, 1e-3, in, out, 0, 1);
  }
};

/// The force on j is `normal_force` along n, from the separation (dx, dy) of j's image from i,
/// under the law written here or the engine's frictionless one (k_n = 1000 for both).
void expect_normal_force(const TwoDisks& disks, double dx, double dy, double normal_force,
                         bool undamped) {
  ContactParameters law;
  law.normal_stiffness = 1000.0;
  const double r = std::hypot(dx, dy);
  const double nx = dx / r, ny = dy / r;
  for (bool use_view : {true, false}) {
    double fx = -1, fy = -1;
    const PairSums sums = undamped ? disks.force<UndampedSpringLaw>(law, use_view, fx, fy)
                                   : disks.force<FrictionlessLaw>(law, use_view, fx, fy);
    const char* source = use_view ? "grain view" : "grain arrays";
    EXPECT_NEAR(fx, normal_force * nx, 1e-12 * std::fabs(normal_force)) << source;
    EXPECT_NEAR(fy, normal_force * ny, 1e-12 * std::fabs(normal_force)) << source;
    EXPECT_EQ(sums.contacts, 1) << source;
    // The contact part of sum f (x) l: with f = -F on i and l = r_i - r_j, F_a dx_b.
    EXPECT_NEAR(sums.virial_xx, fx * dx, 1e-12 * std::fabs(normal_force)) << source;
    EXPECT_NEAR(sums.virial_xy, fx * dy, 1e-12 * std::fabs(normal_force)) << source;
    EXPECT_NEAR(sums.virial_yx, fy * dx, 1e-12 * std::fabs(normal_force)) << source;
    EXPECT_NEAR(sums.virial_yy, fy * dy, 1e-12 * std::fabs(normal_force)) << source;
  }
}

LeesEdwardsBox sheared_box() {
  LeesEdwardsBox box;
  box.length = 10.0;
  box.height = 8.0;
  box.offset = 2.5;
  box.shear_rate = 0.1;
  return box;
}

TEST(ContactEvaluators, SecondLawGivesTheAnalyticForceOfTwoDisks) {
  // Radii 0.5 and 0.6, centres 0.8 apart at 0.3 rad: overlap 0.3; j approaches i at speed 2,
  // which this law ignores.
  const double angle = 0.3, distance = 0.8;
  const double dx = distance * std::cos(angle), dy = distance * std::sin(angle);
  const TwoDisks disks(sheared_box(), 3.0, 4.0, 0.5, 3.0 + dx, 4.0 + dy, 0.6,
                       -2.0 * std::cos(angle), -2.0 * std::sin(angle), 2.0);
  ASSERT_NO_FATAL_FAILURE(expect_normal_force(disks, dx, dy, 1000.0 * 0.3, true));
}

TEST(ContactEvaluators, SecondLawAcrossTheLeesEdwardsBoundary) {
  // j's image below (one cell down: x - offset, y - H) sits at (0.5, -0.6) from i, |r| =
  // sqrt(0.61).
  const LeesEdwardsBox box = sheared_box();
  const TwoDisks disks(box, 5.0, 0.2, 0.5, 5.0 + 0.5 + box.offset, 0.2 - 0.6 + box.height, 0.6, 0.0,
                       0.0, 2.0);
  ASSERT_NO_FATAL_FAILURE(
      expect_normal_force(disks, 0.5, -0.6, 1000.0 * (1.1 - std::sqrt(0.61)), true));
}

TEST(ContactEvaluators, SecondLawGivesNoForceBeyondContact) {
  // 1.2 apart, radii summing to 1.1, approaching fast.
  const TwoDisks disks(sheared_box(), 3.0, 4.0, 0.5, 4.2, 4.0, 0.6, -5.0, 0.0, 2.0);
  ContactParameters law;
  for (bool use_view : {true, false}) {
    double fx = -1, fy = -1;
    const PairSums sums = disks.force<UndampedSpringLaw>(law, use_view, fx, fy);
    EXPECT_EQ(fx, 0.0);
    EXPECT_EQ(fy, 0.0);
    EXPECT_EQ(sums.contacts, 0);
  }
}

TEST(ContactEvaluators, EngineLawThroughTheSameHarnessAddsItsDashpot) {
  // The pair of the first test under the engine's frictionless law: k delta - eta v_n, with
  // v_n = -2 (approaching) and eta = 2.
  const double angle = 0.3, distance = 0.8;
  const double dx = distance * std::cos(angle), dy = distance * std::sin(angle);
  const TwoDisks disks(sheared_box(), 3.0, 4.0, 0.5, 3.0 + dx, 4.0 + dy, 0.6,
                       -2.0 * std::cos(angle), -2.0 * std::sin(angle), 2.0);
  ASSERT_NO_FATAL_FAILURE(expect_normal_force(disks, dx, dy, 1000.0 * 0.3 + 2.0 * 2.0, false));
}

}  // namespace
}  // namespace shearcell
