// PairCorrelationAccumulator: g(r) and the vortex size l of hand-built configurations against
// hand-computed values (with and without self pairs, across the sheared boundary, grains shared by
// two vortices), the fast pair loop against a naive one, block errors, and checkpoint round trips.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include "src/analysis/pair_correlation.h"
#include "src/engine/state_archive.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace shearcell {
namespace {

// Vortices held as compressed rows, with a VortexSets view on them.
struct OwnedVortices {
  std::vector<std::int32_t> offsets{0};
  std::vector<std::int32_t> grains;
  void add(std::initializer_list<std::int32_t> members) {
    grains.insert(grains.end(), members);
    offsets.push_back(static_cast<std::int32_t>(grains.size()));
  }
  VortexSets view() const { return {offsets, grains}; }
};

// Five grains in a 20 x 20 cell (r_max 10, 100 bins of 0.1). Distances (bin, from a script, each
// at least 0.02 from a bin edge): 0-1 1.230 (12), 0-2 3.570 (35), 0-3 1.749 (17, across x),
// 1-2 3.776 (37), 1-3 2.946 (29), 2-3 3.477 (34); grain 4 is farther than 10 from all.
const std::vector<double> kX = {1.0, 2.23, 1.0, 19.33, 10.5};
const std::vector<double> kY = {1.0, 1.0, 4.57, 1.52, 11.0};
const LeesEdwardsBox kBox{20.0, 20.0, 0.0, 0.0};

PairCorrelationOptions options_for(double r_max, bool self_pairs) {
  PairCorrelationOptions options;
  options.r_max = r_max;
  options.self_pairs = self_pairs;
  return options;
}

/// The accumulator's checkpoint fields, as a run's checkpoint holds them.
io::CheckpointData saved_checkpoint(PairCorrelationAccumulator& accumulator) {
  io::CheckpointData data;
  SavingArchive saving(data);
  accumulator.visit(saving, "analysis/gr/");
  return data;
}

/// Loads `data` into the accumulator (std::invalid_argument when its layout differs).
void load_checkpoint(PairCorrelationAccumulator& accumulator, const io::CheckpointData& data) {
  LoadingArchive loading(data, "checkpoint.h5");
  accumulator.visit(loading, "analysis/gr/");
}

// Vortices {0, 1, 3} and {2, 3}: grain 3 is in both, so pair 2-3 is "same" through a vortex that
// is not grain 3's primary one.
OwnedVortices shared_grain_vortices() {
  OwnedVortices vortices;
  vortices.add({0, 1, 3});
  vortices.add({2, 3});
  return vortices;
}

TEST(PairCorrelation, HandBuiltConfigurationWithSelfPairs) {
  PairCorrelationAccumulator accumulator(options_for(10.0, true));
  ASSERT_EQ(accumulator.bin_count(), 100u);
  const OwnedVortices vortices = shared_grain_vortices();
  accumulator.add_snapshot(kX, kY, kBox, vortices.view());
  accumulator.add_snapshot(kX, kY, kBox, vortices.view());
  const PairCorrelationResult r = accumulator.result();
  EXPECT_EQ(r.snapshots, 2);
  for (std::size_t b = 0; b < 100; ++b) {
    const bool paired = b == 12 || b == 17 || b == 29 || b == 34 || b == 35 || b == 37;
    const bool same = b == 12 || b == 17 || b == 29 || b == 34;
    EXPECT_EQ(r.all_pairs[b], paired ? 2 : 0) << "bin " << b;
    EXPECT_EQ(r.same_pairs[b], same ? 2 : 0) << "bin " << b;
    EXPECT_EQ(r.g[b], same ? 1.0 : 0.0) << "bin " << b;
  }
  EXPECT_DOUBLE_EQ(r.bin_centre[12], 1.25);
  EXPECT_EQ(r.self_all, 10);
  EXPECT_EQ(r.self_same, 8);
  EXPECT_DOUBLE_EQ(r.self_g, 0.8);
  // l = (1 * 0.8 + (1.25 + 1) + (1.75 + 1) + (2.95 + 1) + (3.45 + 1)) / (0.8 + 4) = 14.2 / 4.8.
  EXPECT_NEAR(r.vortex_size, 14.2 / 4.8, 1e-12);
}

TEST(PairCorrelation, HandBuiltConfigurationWithoutSelfPairs) {
  PairCorrelationAccumulator accumulator(options_for(10.0, false));
  const OwnedVortices vortices = shared_grain_vortices();
  accumulator.add_snapshot(kX, kY, kBox, vortices.view());
  const PairCorrelationResult r = accumulator.result();
  EXPECT_EQ(r.self_all, 0);
  EXPECT_EQ(r.self_same, 0);
  // l = ((1.25 + 1) + (1.75 + 1) + (2.95 + 1) + (3.45 + 1)) / 4 = 13.4 / 4.
  EXPECT_NEAR(r.vortex_size, 13.4 / 4.0, 1e-12);
}

TEST(PairCorrelation, PairsAcrossTheShearedBoundaryUseTheShiftedImage) {
  // Offset 7.3: grain 1 at the top sees grain 0 at the bottom 1.518 away (bin 15); ignoring the
  // offset it would be 8.3 away. Grain 2 is in no vortex: 0-2 1.676 (16), 1-2 2.833 (28).
  const LeesEdwardsBox box{20.0, 20.0, 7.3, 0.05};
  const std::vector<double> x = {3.0, 11.23, 3.5}, y = {0.4, 19.2, 2.0};
  OwnedVortices vortices;
  vortices.add({0, 1});
  PairCorrelationAccumulator accumulator(options_for(10.0, true));
  accumulator.add_snapshot(x, y, box, vortices.view());
  const PairCorrelationResult r = accumulator.result();
  EXPECT_EQ(r.all_pairs[15], 1);
  EXPECT_EQ(r.same_pairs[15], 1);
  EXPECT_EQ(r.all_pairs[16], 1);
  EXPECT_EQ(r.same_pairs[16], 0);
  EXPECT_EQ(r.all_pairs[28], 1);
  EXPECT_EQ(r.all_pairs[83], 0);
  // l = (1 * 2/3 + (1.55 + 1) * 1) / (2/3 + 1).
  EXPECT_NEAR(r.vortex_size, (2.0 / 3.0 + 2.55) / (5.0 / 3.0), 1e-12);
}

TEST(PairCorrelation, NoVortexGivesNaNSize) {
  PairCorrelationAccumulator accumulator(options_for(10.0, true));
  accumulator.add_snapshot(kX, kY, kBox, OwnedVortices{}.view());
  const PairCorrelationResult r = accumulator.result();
  EXPECT_EQ(r.self_same, 0);
  EXPECT_EQ(r.all_pairs[12], 1);
  EXPECT_TRUE(std::isnan(r.vortex_size));
}

// Random grains in a sheared cell and random vortices, some grains in two of them.
struct RandomScene {
  LeesEdwardsBox box{30.0, 25.0, 11.7, 0.1};
  std::vector<double> x, y;
  OwnedVortices vortices;
  std::vector<std::set<std::int32_t>> membership;  // per grain: its vortices
};

RandomScene random_scene(std::size_t grains, std::uint64_t seed) {
  RandomScene scene;
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (std::size_t g = 0; g < grains; ++g) {
    scene.x.push_back(unit(generator) * scene.box.length);
    scene.y.push_back(unit(generator) * scene.box.height);
  }
  scene.membership.resize(grains);
  std::int32_t label = 0;
  for (std::size_t start = 0; start + 8 < grains; start += 13, ++label) {
    std::set<std::int32_t> members;
    const auto size = 2 + static_cast<std::size_t>(unit(generator) * 12);
    while (members.size() < size) {
      members.insert(static_cast<std::int32_t>(unit(generator) * static_cast<double>(grains)));
    }
    scene.vortices.grains.insert(scene.vortices.grains.end(), members.begin(), members.end());
    scene.vortices.offsets.push_back(static_cast<std::int32_t>(scene.vortices.grains.size()));
    for (const std::int32_t g : members) scene.membership[g].insert(label);
  }
  return scene;
}

TEST(PairCorrelation, FastLoopMatchesNaivePairLoop) {
  const RandomScene scene = random_scene(900, 21);
  std::size_t in_several = 0;
  for (const auto& m : scene.membership) in_several += m.size() >= 2 ? 1 : 0;
  ASSERT_GT(in_several, 10u);

  PairCorrelationOptions options = options_for(12.0, true);
  options.bin_width = 0.07;
  PairCorrelationAccumulator accumulator(options);
  accumulator.add_snapshot(scene.x, scene.y, scene.box, scene.vortices.view());
  const PairCorrelationResult r = accumulator.result();

  const std::size_t bins = accumulator.bin_count();
  std::vector<std::int64_t> all(bins, 0), same(bins, 0);
  const double cutoff = std::min(bins * options.bin_width, 12.5);
  for (std::size_t i = 0; i < scene.x.size(); ++i) {
    for (std::size_t j = i + 1; j < scene.x.size(); ++j) {
      const PairSeparation s =
          separation(scene.box, scene.x[i], scene.y[i], scene.x[j], scene.y[j]);
      const double distance = std::sqrt(s.dx * s.dx + s.dy * s.dy);
      if (distance >= cutoff) continue;
      const auto bin = static_cast<std::size_t>(std::floor(distance / options.bin_width));
      ++all[bin];
      const auto& a = scene.membership[i];
      const auto& b = scene.membership[j];
      const bool shared =
          std::any_of(a.begin(), a.end(), [&](std::int32_t v) { return b.count(v); });
      same[bin] += shared ? 1 : 0;
    }
  }
  EXPECT_EQ(r.all_pairs, all);
  EXPECT_EQ(r.same_pairs, same);
  std::int64_t members = 0;
  for (const auto& m : scene.membership) members += m.empty() ? 0 : 1;
  EXPECT_EQ(r.self_all, 900);
  EXPECT_EQ(r.self_same, members);
}

TEST(PairCorrelation, CellSmallerThanRMaxClipsAtHalfTheSide) {
  RandomScene scene = random_scene(400, 3);
  scene.box = {6.0, 8.0, 1.3, 0.1};
  for (auto& x : scene.x) x *= 6.0 / 30.0;
  for (auto& y : scene.y) y *= 8.0 / 25.0;
  PairCorrelationAccumulator accumulator(options_for(5.0, true));
  accumulator.add_snapshot(scene.x, scene.y, scene.box, scene.vortices.view());
  const PairCorrelationResult r = accumulator.result();
  for (std::size_t b = 0; b < 30; ++b) EXPECT_GT(r.all_pairs[b], 0) << "bin " << b;
  for (std::size_t b = 30; b < 50; ++b) EXPECT_EQ(r.all_pairs[b], 0) << "bin " << b;
}

TEST(PairCorrelation, IdenticalForAnyThreadCount) {
#ifdef _OPENMP
  const RandomScene scene = random_scene(1500, 8);
  const int threads = omp_get_max_threads();
  PairCorrelationAccumulator one(options_for(12.0, true)), two(options_for(12.0, true));
  omp_set_num_threads(1);
  one.add_snapshot(scene.x, scene.y, scene.box, scene.vortices.view());
  omp_set_num_threads(2);
  two.add_snapshot(scene.x, scene.y, scene.box, scene.vortices.view());
  omp_set_num_threads(threads);
  EXPECT_EQ(one.result().all_pairs, two.result().all_pairs);
  EXPECT_EQ(one.result().same_pairs, two.result().same_pairs);
#else
  GTEST_SKIP() << "built without OpenMP";
#endif
}

TEST(PairCorrelation, BlockErrorFromContiguousSnapshotBlocks) {
  // 4 snapshots in 2 blocks: A A | B B. A as above (l_A = 14.2 / 4.8); B has the one vortex
  // {0, 1, 2}: same pairs in bins 12, 35, 37, self 3 of 5, l_B = (0.6 + 2.25 + 4.55 + 4.75) / 3.6.
  PairCorrelationOptions options = options_for(10.0, true);
  options.expected_snapshots = 4;
  options.blocks = 2;
  PairCorrelationAccumulator accumulator(options);
  const OwnedVortices a = shared_grain_vortices();
  OwnedVortices one_vortex;
  one_vortex.add({0, 1, 2});
  const OwnedVortices& b = one_vortex;
  for (const OwnedVortices* v : {&a, &a, &b, &b}) {
    accumulator.add_snapshot(kX, kY, kBox, v->view());
  }
  const PairCorrelationResult r = accumulator.result();
  const double l_a = 14.2 / 4.8, l_b = 12.15 / 3.6;
  ASSERT_EQ(r.block_vortex_size.size(), 2u);
  EXPECT_NEAR(r.block_vortex_size[0], l_a, 1e-12);
  EXPECT_NEAR(r.block_vortex_size[1], l_b, 1e-12);
  // Two blocks: std (ddof 1) = |l_a - l_b| / sqrt 2, over sqrt 2.
  EXPECT_NEAR(r.vortex_size_err, std::abs(l_a - l_b) / 2.0, 1e-12);
  // Pooled: g = 1 at bin 12, 1/2 at 17 29 34 35 37, self 14 / 20:
  // l = (0.7 + 2.25 + (2.75 + 3.95 + 4.45 + 4.55 + 4.75) / 2) / (0.7 + 1 + 5 / 2).
  EXPECT_NEAR(r.vortex_size, (0.7 + 2.25 + 20.45 / 2.0) / 4.2, 1e-12);
}

TEST(PairCorrelation, SaveLoadMidStreamIsIdentical) {
  const RandomScene first = random_scene(600, 30), second = random_scene(600, 31);
  PairCorrelationOptions options = options_for(12.0, true);
  options.expected_snapshots = 3;
  options.blocks = 3;
  PairCorrelationAccumulator uninterrupted(options);
  for (const RandomScene* s : {&first, &second, &first}) {
    uninterrupted.add_snapshot(s->x, s->y, s->box, s->vortices.view());
  }
  PairCorrelationAccumulator before(options);
  before.add_snapshot(first.x, first.y, first.box, first.vortices.view());
  io::CheckpointData data = saved_checkpoint(before);
  PairCorrelationAccumulator resumed(options);
  load_checkpoint(resumed, data);
  resumed.add_snapshot(second.x, second.y, second.box, second.vortices.view());
  resumed.add_snapshot(first.x, first.y, first.box, first.vortices.view());
  const PairCorrelationResult a = uninterrupted.result(), b = resumed.result();
  EXPECT_EQ(a.all_pairs, b.all_pairs);
  EXPECT_EQ(a.same_pairs, b.same_pairs);
  EXPECT_EQ(a.vortex_size, b.vortex_size);
  EXPECT_EQ(a.vortex_size_err, b.vortex_size_err);
  EXPECT_TRUE(std::isfinite(a.vortex_size_err));

  PairCorrelationOptions other = options;
  other.bin_width = 0.2;
  PairCorrelationAccumulator mismatched(other);
  EXPECT_THROW(load_checkpoint(mismatched, data), std::invalid_argument);
}

TEST(PairCorrelation, RejectsBadInput) {
  EXPECT_THROW(PairCorrelationAccumulator(options_for(0.0, true)), std::invalid_argument);
  PairCorrelationOptions narrow = options_for(0.05, true);  // less than one bin
  EXPECT_THROW(PairCorrelationAccumulator{narrow}, std::invalid_argument);
  PairCorrelationAccumulator accumulator(options_for(10.0, true));
  OwnedVortices outside;
  outside.add({0, 7});
  EXPECT_THROW(accumulator.add_snapshot(kX, kY, kBox, outside.view()), std::invalid_argument);
}

}  // namespace
}  // namespace shearcell

namespace shearcell {
namespace {

// The snapshots first, second, first counted in one go, and counted again by an accumulator of
// `resumed_options` that loads the checkpoint taken after the first (by one of `options`), edited
// by `edit` first. Returns both results and the checkpoint as loaded.
struct ResumedAfterFirst {
  PairCorrelationResult uninterrupted, resumed;
  io::CheckpointData checkpoint;
};

template <class Edit>
ResumedAfterFirst resume_after_first(const RandomScene& first, const RandomScene& second,
                                     const PairCorrelationOptions& options,
                                     const PairCorrelationOptions& resumed_options, Edit&& edit) {
  PairCorrelationAccumulator uninterrupted(options), before(options), resumed(resumed_options);
  for (const RandomScene* s : {&first, &second, &first})
    uninterrupted.add_snapshot(s->x, s->y, s->box, s->vortices.view());
  before.add_snapshot(first.x, first.y, first.box, first.vortices.view());
  ResumedAfterFirst out;
  out.checkpoint = saved_checkpoint(before);
  edit(out.checkpoint);
  load_checkpoint(resumed, out.checkpoint);
  resumed.add_snapshot(second.x, second.y, second.box, second.vortices.view());
  resumed.add_snapshot(first.x, first.y, first.box, first.vortices.view());
  out.uninterrupted = uninterrupted.result();
  out.resumed = resumed.result();
  return out;
}

TEST(PairCorrelation, ACheckpointOfTheEverySnapshotLayoutContinuesCountingEverySnapshot) {
  // Checkpoints written when every snapshot counted all pairs: a four-entry layout and no
  // reference counts. A run configured with sparse references continues them as they began.
  const RandomScene first = random_scene(600, 30), second = random_scene(600, 31);
  PairCorrelationOptions every = options_for(12.0, true);
  every.expected_snapshots = 3;
  every.blocks = 3;
  every.exact_within = 12.0;  // every bin counted in every snapshot, as those checkpoints did
  PairCorrelationOptions sparse = every;
  sparse.reference_every = 2;
  sparse.exact_within = 3.0;
  ResumedAfterFirst r =
      resume_after_first(first, second, every, sparse, [](io::CheckpointData& data) {
        data.integers["analysis/gr/layout"].resize(4);
        data.integers.erase("analysis/gr/reference_snapshots");
      });
  const PairCorrelationResult &a = r.uninterrupted, &b = r.resumed;
  io::CheckpointData& data = r.checkpoint;
  EXPECT_EQ(b.reference_snapshots, 3);
  EXPECT_EQ(a.all_pairs, b.all_pairs);
  EXPECT_EQ(a.same_pairs, b.same_pairs);
  EXPECT_EQ(a.vortex_size, b.vortex_size);
  EXPECT_EQ(a.vortex_size_err, b.vortex_size_err);
  // Loaded as it is, the same record under the sparse layout would be refused.
  data.integers["analysis/gr/layout"].push_back(1);
  PairCorrelationAccumulator refusing(sparse);
  EXPECT_THROW(load_checkpoint(refusing, data), std::invalid_argument);
}

TEST(PairCorrelation, ReferenceSnapshotsKeepTheNearBinsExact) {
  // Three different snapshots; B counts all pairs beyond 3 d in the first only.
  std::vector<RandomScene> scenes = {random_scene(900, 31), random_scene(900, 32),
                                     random_scene(900, 33)};
  for (RandomScene& s : scenes) s.box.offset = 7.3;  // rows across y meet shifted neighbours
  PairCorrelationOptions every = options_for(12.0, true);
  PairCorrelationOptions sparse = every;
  sparse.reference_every = 1000;
  sparse.exact_within = 3.0;
  PairCorrelationAccumulator a(every), b(sparse), first(every);
  for (const RandomScene& s : scenes) {
    a.add_snapshot(s.x, s.y, s.box, s.vortices.view());
    b.add_snapshot(s.x, s.y, s.box, s.vortices.view());
  }
  first.add_snapshot(scenes[0].x, scenes[0].y, scenes[0].box, scenes[0].vortices.view());
  const PairCorrelationResult ra = a.result(), rb = b.result(), r1 = first.result();
  EXPECT_EQ(rb.reference_snapshots, 1);
  EXPECT_EQ(ra.reference_snapshots, 3);
  EXPECT_EQ(rb.same_pairs, ra.same_pairs);
  for (std::size_t bin = 0; bin < rb.all_pairs.size(); ++bin) {
    if (bin < 30) {
      EXPECT_EQ(rb.all_pairs[bin], ra.all_pairs[bin]) << "bin " << bin;
      EXPECT_EQ(rb.all_pairs_per_window[bin], static_cast<double>(ra.all_pairs[bin]));
    } else {
      EXPECT_EQ(rb.all_pairs[bin], r1.all_pairs[bin]) << "bin " << bin;
      EXPECT_EQ(rb.all_pairs_per_window[bin], 3.0 * static_cast<double>(r1.all_pairs[bin]));
    }
  }
  EXPECT_GT(ra.all_pairs[29], 0);
}

TEST(PairCorrelation, RepeatedSnapshotGivesTheSameSizeFromOneReference) {
  const RandomScene s = random_scene(900, 41);
  PairCorrelationOptions every = options_for(12.0, true);
  every.expected_snapshots = 20;
  PairCorrelationOptions sparse = every;
  sparse.reference_every = 7;
  sparse.exact_within = 2.0;
  PairCorrelationAccumulator a(every), b(sparse);
  for (int k = 0; k < 20; ++k) {
    a.add_snapshot(s.x, s.y, s.box, s.vortices.view());
    b.add_snapshot(s.x, s.y, s.box, s.vortices.view());
  }
  const PairCorrelationResult ra = a.result(), rb = b.result();
  EXPECT_EQ(rb.reference_snapshots, 3);  // snapshots 0, 7, 14
  EXPECT_DOUBLE_EQ(rb.vortex_size, ra.vortex_size);
  for (std::size_t bin = 0; bin < ra.g.size(); ++bin) EXPECT_DOUBLE_EQ(rb.g[bin], ra.g[bin]);
}

TEST(PairCorrelation, ReferenceIntervalFollowsThePairBudget) {
  EXPECT_EQ(reference_interval(400, 100, 5e7), 1);  // 79,800 pairs: every snapshot affordable
  // 6,546,771 pairs: 7 references affordable, every 15th snapshot (7 of 100).
  EXPECT_EQ(reference_interval(3619, 100, 5e7), 15);
  EXPECT_EQ(reference_interval(14600, 100, 5e7), 100);  // one reference at least
  EXPECT_EQ(reference_interval(14600, 1, 5e7), 1);
}

}  // namespace
}  // namespace shearcell

namespace shearcell {
namespace {

PairCorrelationOptions homogeneous_options(double exact_within, std::int64_t near_every) {
  PairCorrelationOptions o = options_for(12.0, true);
  o.far_pairs = FarPairs::Homogeneous;
  o.exact_within = exact_within;
  o.near_every = near_every;
  return o;
}

TEST(PairCorrelationHomogeneous, FarBinsHoldTheEvenCountOfEachSnapshotsCell) {
  RandomScene a = random_scene(900, 51), b = random_scene(900, 52);
  b.box.height = 24.0;  // the second snapshot's cell is smaller: its own density counts
  PairCorrelationAccumulator accumulator(homogeneous_options(3.0, 1));
  accumulator.add_snapshot(a.x, a.y, a.box, a.vortices.view());
  accumulator.add_snapshot(b.x, b.y, b.box, b.vortices.view());
  const PairCorrelationResult r = accumulator.result();
  EXPECT_EQ(r.reference_snapshots, 0);
  const double pairs = 0.5 * 900.0 * 899.0;
  for (std::size_t bin = 30; bin < r.all_pairs_per_window.size(); ++bin) {
    const double r1 = 0.1 * static_cast<double>(bin), r2 = r1 + 0.1;
    const double annulus = std::numbers::pi * (r2 * r2 - r1 * r1);
    const double expected = pairs * annulus / (a.box.length * a.box.height) +
                            pairs * annulus / (b.box.length * b.box.height);
    EXPECT_NEAR(r.all_pairs_per_window[bin], expected, 1e-9 * expected) << "bin " << bin;
    EXPECT_EQ(r.all_pairs[bin], 0) << "bin " << bin;  // nothing counted beyond 3 d
  }
  EXPECT_GT(r.all_pairs[29], 0);  // the near bins are counted
}

TEST(PairCorrelationHomogeneous, NearBinsFromTheCellListEqualABruteForceCountOnAnyThreads) {
  // Enough grains for the threaded cell-list count; 1 and 2 threads against the full triangle.
  const RandomScene scene = random_scene(3000, 61);
  const double exact_within = 6.0;
  std::vector<std::int64_t> expected(120, 0);
  for (std::size_t i = 0; i < scene.x.size(); ++i) {
    for (std::size_t j = i + 1; j < scene.x.size(); ++j) {
      const PairSeparation s =
          separation(scene.box, scene.x[i], scene.y[i], scene.x[j], scene.y[j]);
      const double distance = std::sqrt(s.dx * s.dx + s.dy * s.dy);
      if (distance < exact_within) ++expected[static_cast<std::size_t>(distance / 0.1)];
    }
  }
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
  for (const int t : {1, 2}) {
    omp_set_num_threads(t);
#else
  for (const int t : {1}) {
#endif
    SCOPED_TRACE(t);
    PairCorrelationAccumulator accumulator(homogeneous_options(exact_within, 1));
    accumulator.add_snapshot(scene.x, scene.y, scene.box, scene.vortices.view());
    const PairCorrelationResult r = accumulator.result();
    for (std::size_t bin = 0; bin < expected.size(); ++bin) {
      const std::int64_t counted = bin < 60 ? expected[bin] : 0;  // nothing counted beyond 6 d
      EXPECT_EQ(r.all_pairs[bin], counted) << "bin " << bin;
    }
  }
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
}

TEST(PairCorrelationHomogeneous, EvenCountAgreesWithCountedPairsOfUniformPoints) {
  // Independent uniform points in a sheared cell: the counted far bins scatter about the even
  // count by their Poisson noise, across the boundary's shifted images too.
  PairCorrelationOptions counted = options_for(12.0, true);
  counted.exact_within = 3.0;
  PairCorrelationAccumulator homogeneous(homogeneous_options(3.0, 1)), exact(counted);
  for (std::uint64_t seed = 60; seed < 64; ++seed) {
    const RandomScene s = random_scene(2000, seed);
    homogeneous.add_snapshot(s.x, s.y, s.box, s.vortices.view());
    exact.add_snapshot(s.x, s.y, s.box, s.vortices.view());
  }
  const PairCorrelationResult h = homogeneous.result(), c = exact.result();
  // Summed over 1 d rings, so that each holds thousands of pairs.
  for (std::size_t ring = 3; ring < 12; ++ring) {
    double even = 0.0, found = 0.0;
    for (std::size_t bin = 10 * ring; bin < 10 * ring + 10; ++bin) {
      even += h.all_pairs_per_window[bin];
      found += c.all_pairs_per_window[bin];
    }
    EXPECT_NEAR(found, even, 5.0 * std::sqrt(even)) << "ring " << ring;
  }
  EXPECT_EQ(h.same_pairs, c.same_pairs);
}

TEST(PairCorrelationHomogeneous, NearBinsEveryKthSnapshotScaleToTheWindow) {
  // One snapshot repeated: counting its near bins in 3 of 9 snapshots and scaling by 9 / 3 gives
  // exactly the counts of every snapshot, and so the same g and l.
  const RandomScene s = random_scene(900, 71);
  PairCorrelationOptions every = homogeneous_options(3.0, 1), sparse = homogeneous_options(3.0, 4);
  every.expected_snapshots = sparse.expected_snapshots = 9;
  every.blocks = sparse.blocks = 3;
  PairCorrelationAccumulator a(every), b(sparse);
  for (int k = 0; k < 9; ++k) {
    a.add_snapshot(s.x, s.y, s.box, s.vortices.view());
    b.add_snapshot(s.x, s.y, s.box, s.vortices.view());
  }
  const PairCorrelationResult ra = a.result(), rb = b.result();
  for (std::size_t bin = 0; bin < 30; ++bin) {
    EXPECT_EQ(rb.all_pairs[bin] * 3, ra.all_pairs[bin]) << "bin " << bin;  // snapshots 0, 4, 8
    EXPECT_DOUBLE_EQ(rb.all_pairs_per_window[bin], ra.all_pairs_per_window[bin]);
  }
  EXPECT_DOUBLE_EQ(rb.vortex_size, ra.vortex_size);
  ASSERT_EQ(rb.block_vortex_size.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_DOUBLE_EQ(rb.block_vortex_size[k], ra.block_vortex_size[k]);
}

TEST(PairCorrelationHomogeneous, SaveLoadMidStreamIsIdentical) {
  const RandomScene first = random_scene(600, 80), second = random_scene(600, 81);
  PairCorrelationOptions options = homogeneous_options(3.0, 2);
  options.expected_snapshots = 4;
  options.blocks = 2;
  const std::vector<const RandomScene*> order = {&first, &second, &second, &first};
  PairCorrelationAccumulator uninterrupted(options), before(options), resumed(options);
  for (const RandomScene* s : order)
    uninterrupted.add_snapshot(s->x, s->y, s->box, s->vortices.view());
  before.add_snapshot(first.x, first.y, first.box, first.vortices.view());
  io::CheckpointData data = saved_checkpoint(before);
  load_checkpoint(resumed, data);
  for (std::size_t k = 1; k < order.size(); ++k)
    resumed.add_snapshot(order[k]->x, order[k]->y, order[k]->box, order[k]->vortices.view());
  const PairCorrelationResult a = uninterrupted.result(), b = resumed.result();
  EXPECT_EQ(a.all_pairs, b.all_pairs);
  EXPECT_EQ(a.all_pairs_per_window, b.all_pairs_per_window);
  EXPECT_EQ(a.vortex_size, b.vortex_size);
  EXPECT_EQ(a.vortex_size_err, b.vortex_size_err);
  // A run whose far bins are counted refuses the checkpoint.
  PairCorrelationOptions other = options;
  other.far_pairs = FarPairs::Counted;
  other.near_every = 1;  // counted far bins count the near bins in every snapshot
  PairCorrelationAccumulator counted(other);
  EXPECT_THROW(load_checkpoint(counted, data), std::invalid_argument);
}

TEST(PairCorrelationHomogeneous, ACheckpointWithCountedFarBinsContinuesCountingThem) {
  // A checkpoint of the six-entry layout (far bins counted, near bins in every snapshot) loaded
  // by a run configured for homogeneous far bins continues as it began.
  const RandomScene first = random_scene(600, 90), second = random_scene(600, 91);
  PairCorrelationOptions counted = options_for(12.0, true);
  counted.exact_within = 3.0;
  counted.reference_every = 2;
  counted.expected_snapshots = 3;
  counted.blocks = 3;
  PairCorrelationOptions homogeneous = counted;
  homogeneous.far_pairs = FarPairs::Homogeneous;
  const ResumedAfterFirst r =
      resume_after_first(first, second, counted, homogeneous, [](io::CheckpointData&) {});
  EXPECT_EQ(r.checkpoint.integers.at("analysis/gr/layout").size(), 6u);
  const PairCorrelationResult &a = r.uninterrupted, &b = r.resumed;
  EXPECT_EQ(b.reference_snapshots, 2);
  EXPECT_EQ(a.all_pairs_per_window, b.all_pairs_per_window);
  EXPECT_EQ(a.vortex_size, b.vortex_size);
}

}  // namespace
}  // namespace shearcell
