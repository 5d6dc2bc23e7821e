// VortexTracker: the frame-to-frame matcher on hand-built frames (continuation, birth, death,
// merge and split counted; ties to the lowest index), the rigid rotation of a synthetic vortex
// across the sheared boundary recovered exactly, the Kaplan–Meier restricted mean against hand
// and analytic values, the grains' steps, and a checkpoint round trip mid-run.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "src/analysis/vortex_tracks.h"
#include "src/engine/state_archive.h"

namespace shearcell {
namespace {

struct OwnedVortices {
  std::vector<std::int32_t> offsets{0};
  std::vector<std::int32_t> grains;
  void add(std::int32_t first, std::int32_t last, std::vector<std::int32_t> extra = {}) {
    for (std::int32_t g = first; g < last; ++g) grains.push_back(g);
    grains.insert(grains.end(), extra.begin(), extra.end());
    offsets.push_back(static_cast<std::int32_t>(grains.size()));
  }
  VortexSets view() const { return {offsets, grains}; }
  // Each grain's first vortex, -1 for none.
  std::vector<std::int32_t> labels(std::size_t grains_total) const {
    std::vector<std::int32_t> label(grains_total, -1);
    for (std::size_t v = offsets.size() - 1; v-- > 0;)
      for (std::int32_t k = offsets[v]; k < offsets[v + 1]; ++k) label[grains[k]] = v;
    return label;
  }
};

TEST(VortexTracks, MatcherCountsBirthsDeathsMergesAndSplits) {
  OwnedVortices before, after;
  before.add(0, 10);        // A
  before.add(10, 20);       // B: splits into two halves
  before.add(20, 30);       // C: merges with D
  before.add(30, 40);       // D
  after.add(0, 10);         // 0: continues A
  after.add(10, 15, {40});  // 1: half of B (5 of 6 grains from B), continues it (tie, lower)
  after.add(15, 20, {41});  // 2: the other half: a split, a new track
  after.add(20, 40);        // 3: C and D (10 each): continues C (tie, lower), D merged in
  after.add(50, 56);        // 4: new
  const FrameMatch m = VortexTracker::match(before.view(), after.view(), 60, 0.5);
  EXPECT_EQ(m.predecessor, (std::vector<std::int32_t>{0, 1, -1, 2, -1}));
  EXPECT_EQ(m.births, 2);
  EXPECT_EQ(m.deaths, 1);
  EXPECT_EQ(m.merges, 1);
  EXPECT_EQ(m.splits, 1);
}

TEST(VortexTracks, MatcherNeedsTheOverlapAndPrefersTheLargerShare) {
  OwnedVortices before, after;
  before.add(0, 10);
  before.add(10, 14);
  after.add(0, 3, {10, 11, 12});  // 3 grains of vortex 0, 3 of vortex 1: tie to vortex 0
  after.add(20, 30);              // nothing shared
  after.add(4, 10, {30, 31, 32, 33, 34, 35, 36});  // 6 of 13 from vortex 0: below one half
  const FrameMatch m = VortexTracker::match(before.view(), after.view(), 40, 0.5);
  EXPECT_EQ(m.predecessor, (std::vector<std::int32_t>{0, -1, -1}));
  EXPECT_EQ(m.births, 2);
  EXPECT_EQ(m.deaths, 1);  // vortex 1
  EXPECT_EQ(m.splits, 0);
  // Vortex 0's successor (6 shared, >= 5) is vortex 2, vortex 1's (3 of 4) is vortex 0: one each.
  EXPECT_EQ(m.merges, 0);
  const FrameMatch loose = VortexTracker::match(before.view(), after.view(), 40, 0.4);
  EXPECT_EQ(loose.predecessor, (std::vector<std::int32_t>{-1, -1, 0}));  // 6 > 3: the heir
  EXPECT_EQ(loose.splits, 1);
}

TEST(VortexTracks, RigidRotationAcrossTheShearedBoundaryIsRecovered) {
  const LeesEdwardsBox box{20.0, 16.0, 5.5, 0.3};
  const double omega = 0.37, cx = 3.0, cy = 15.6, vx0 = 0.8, vy0 = -0.2;
  std::vector<double> x, y, vx, vy;
  std::vector<std::int32_t> members;
  for (int k = 0; k < 9; ++k) {
    const double rx = std::cos(0.7 * k) * (0.5 + 0.1 * k), ry = std::sin(0.7 * k) * 0.9;
    double gx = cx + rx, gy = cy + ry;
    double gvx = vx0 - omega * ry, gvy = vy0 + omega * rx;
    wrap_into_cell(box, gx, gy, gvx);  // some grains cross y = H
    x.push_back(gx);
    y.push_back(gy);
    vx.push_back(gvx);
    vy.push_back(gvy);
    members.push_back(k);
  }
  ASSERT_LT(*std::min_element(y.begin(), y.end()), 1.0) << "the vortex must cross the boundary";
  // The centre of mass of the points, unwrapped.
  double mx = 0, my = 0;
  for (int k = 0; k < 9; ++k) {
    mx += std::cos(0.7 * k) * (0.5 + 0.1 * k);
    my += std::sin(0.7 * k) * 0.9;
  }
  mx = cx + mx / 9;
  my = cy + my / 9;
  const VortexMotion m = VortexTracker::rigid_motion(members, x, y, vx, vy, box);
  EXPECT_NEAR(m.rotation_rate, omega, 1e-12);
  // The centre's velocity is the rigid velocity at the centre of mass.
  const double centre_vx = vx0 - omega * (my - cy), centre_vy = vy0 + omega * (mx - cx);
  EXPECT_NEAR(m.drift_vx, centre_vx - streaming_velocity(box, my), 1e-12);
  EXPECT_NEAR(m.drift_vy, centre_vy, 1e-12);
  double wx = mx, wy = my, wvx = 0;
  wrap_into_cell(box, wx, wy, wvx);
  EXPECT_NEAR(m.centre_x, wx, 1e-12);
  EXPECT_NEAR(m.centre_y, wy, 1e-12);
}

TEST(VortexTracks, KaplanMeierMeanByHand) {
  // Completed 1, 2, 3 and one censored at 2: S = 3/4 after 1, 1/2 after 2, 0 after 3; the mean
  // restricted to 3 is 1 + 3/4 + 1/2.
  const std::vector<double> life = {2.0, 1.0, 3.0, 2.0};
  const std::vector<std::uint8_t> censored = {0, 0, 0, 1};
  EXPECT_DOUBLE_EQ(VortexTracker::restricted_mean_lifetime(life, censored), 2.25);
  EXPECT_TRUE(std::isnan(VortexTracker::restricted_mean_lifetime({}, {})));
}

TEST(VortexTracks, KaplanMeierMeanRecoversACensoredGeometricLifetime) {
  // Lifetimes geometric in frames (P(L = k) = p (1 - p)^(k - 1), mean 1 / p = 5), each track
  // censored at an independent uniform time in [1, 30]; the completed mean is biased low.
  std::mt19937_64 generator(7);
  std::geometric_distribution<int> geometric(0.2);
  std::uniform_int_distribution<int> window(1, 30);
  std::vector<double> life;
  std::vector<std::uint8_t> censored;
  double completed = 0;
  int completed_count = 0;
  for (int k = 0; k < 40000; ++k) {
    const int l = geometric(generator) + 1, c = window(generator);
    life.push_back(std::min(l, c));
    censored.push_back(l > c ? 1 : 0);
    if (l <= c) {
      completed += l;
      ++completed_count;
    }
  }
  // Restricted to 30 frames: sum_{k=0}^{29} (1 - p)^k.
  const double expected = (1.0 - std::pow(0.8, 30)) / 0.2;
  EXPECT_NEAR(VortexTracker::restricted_mean_lifetime(life, censored), expected, 0.05);
  EXPECT_LT(completed / completed_count, expected - 0.3);
}

TEST(VortexTracks, TrackerFollowsAVortexAndTheGrainsSteps) {
  // 12 grains; vortex {0..5} lives in frames 1-3 (born after the first frame), vortex {6..11} in
  // frames 0-4 (present in the first frame, alive in the last).
  constexpr std::size_t n = 12;
  VortexTrackOptions o;
  o.interval = 0.1;
  o.expected_frames = 5;
  o.blocks = 5;
  VortexTracker tracker(n, o), resumed(n, o);
  const LeesEdwardsBox box{30.0, 30.0, 0.0, 0.1};
  std::vector<double> x(n), y(n), vx(n, 0.0), vy(n, 0.0), dy(n, 0.0);
  for (std::size_t g = 0; g < n; ++g) {
    x[g] = 5.0 + static_cast<double>(g % 6) + (g >= 6 ? 10.0 : 0.0);
    y[g] = 10.0 + 0.5 * static_cast<double>(g % 3);
  }
  for (std::int64_t frame = 0; frame < 5; ++frame) {
    OwnedVortices v;
    if (frame >= 1 && frame <= 3) v.add(0, 6);
    v.add(6, 12);
    for (std::size_t g = 0; g < n; ++g) dy[g] = 0.1 * static_cast<double>(frame * (g + 1));
    tracker.add_frame(x, y, vx, vy, dy, box, v.view(), v.labels(n));
    if (frame == 2) {  // a checkpoint: the rest goes on in a fresh tracker
      io::CheckpointData data;
      SavingArchive saving(data);
      tracker.visit(saving, "t/");
      LoadingArchive loading(data, "checkpoint.h5");
      resumed.visit(loading, "t/");
    } else if (frame > 2) {
      resumed.add_frame(x, y, vx, vy, dy, box, v.view(), v.labels(n));
    }
  }
  const VortexTrackResult r = tracker.result();
  EXPECT_EQ(r.frames, 5);
  EXPECT_EQ(r.tracks, 2);
  EXPECT_EQ(r.lifetime_tracks, 1);
  EXPECT_EQ(r.censored_tracks, 0);
  EXPECT_NEAR(r.lifetime, 0.3, 1e-12);  // three frames of 0.1
  EXPECT_NEAR(r.completed_lifetime, 0.3, 1e-12);
  EXPECT_EQ(r.births, 1);
  EXPECT_EQ(r.deaths, 1);
  EXPECT_NEAR(r.strain_covered, 0.4, 1e-12);
  EXPECT_NEAR(r.rotation_rate, 0.0, 1e-12);
  // Grains 0..5 stayed from frame 1 to frame 3: step 0.1 (3 - 1)(g + 1); the others' stays began
  // in the first frame and last to the end, so they are not completed.
  ASSERT_EQ(r.steps, 6);
  double squares = 0;
  for (int g = 0; g < 6; ++g) squares += std::pow(0.2 * (g + 1), 2);
  EXPECT_NEAR(r.step_rms, std::sqrt(squares / 6), 1e-12);
  const VortexTrackResult q = resumed.result();
  EXPECT_EQ(q.lifetime, r.lifetime);
  EXPECT_EQ(q.step_rms, r.step_rms);
  EXPECT_EQ(resumed.observations(), tracker.observations());
  EXPECT_EQ(resumed.track_table(), tracker.track_table());
  EXPECT_EQ(tracker.track_table(), (std::vector<std::int64_t>{0, 4, 1, 1, 1, 3, 0, 0}));
}

TEST(VortexTracks, BadOptionsAndLayoutsAreRefused) {
  VortexTrackOptions o;
  o.overlap = 0.0;
  EXPECT_THROW(VortexTracker(4, o), std::invalid_argument);
  o.overlap = 0.5;
  o.interval = -1.0;
  EXPECT_THROW(VortexTracker(4, o), std::invalid_argument);
  o.interval = 0.1;
  VortexTracker a(4, o), b(5, o);
  io::CheckpointData data;
  SavingArchive saving(data);
  a.visit(saving, "t/");
  LoadingArchive loading(data, "checkpoint.h5");
  EXPECT_THROW(b.visit(loading, "t/"), std::invalid_argument);
}

}  // namespace
}  // namespace shearcell
