// The online analyses' checkpoints through the engine's archives: the accumulators write the key
// names and arrays of tests/golden/analysis_checkpoint.txt (a checkpoint of the same inputs kept
// from the map-based format), read it back field for field, and continue from it bit for bit.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <string>
#include <tuple>

#include "src/engine/state_archive.h"
#include "tests/analysis_checkpoint_inputs.h"

namespace shearcell {
namespace {

using namespace checkpoint_inputs;

const std::string kGolden =
    std::string(SHEARCELL_TEST_DATA_DIR) + "/golden/analysis_checkpoint.txt";

void visit_all(Accumulators& accumulators, auto& archive) {
  accumulators.msd.visit(archive, "analysis/msd/");
  accumulators.statistics.visit(archive, "analysis/vortices/");
  accumulators.pair_correlation.visit(archive, "analysis/g/");
  accumulators.tracker.visit(archive, "analysis/tracks/");
}

Arrays saved(Accumulators& accumulators) {
  io::CheckpointData data;
  SavingArchive archive(data);
  visit_all(accumulators, archive);
  EXPECT_TRUE(data.texts.empty());
  return Arrays{data.reals, data.integers};
}

void load(Accumulators& accumulators, const Arrays& arrays) {
  io::CheckpointData data;
  data.reals = arrays.reals;
  data.integers = arrays.integers;
  LoadingArchive archive(data, "golden.h5");
  visit_all(accumulators, archive);
}

Accumulators& at_checkpoint(Accumulators& accumulators) {
  accumulators.add_msd_samples(kCheckpointSamples);
  accumulators.add_frames(kCheckpointFrames);
  return accumulators;
}

Accumulators& to_the_end(Accumulators& accumulators) {
  accumulators.add_msd_samples(kMsdSamples);
  accumulators.add_frames(kFrames);
  return accumulators;
}

TEST(AnalysisCheckpoint, WritesTheKeptKeysAndArrays) {
  const Arrays golden = read_arrays(kGolden);
  ASSERT_GT(golden.reals.size() + golden.integers.size(), 30u);
  Accumulators accumulators;
  // Compared as text: the reals by their bits, so that NaNs and signed zeros count too.
  EXPECT_EQ(arrays_text(saved(at_checkpoint(accumulators))), arrays_text(golden));
}

TEST(AnalysisCheckpoint, ReadsEveryKeptFieldBack) {
  const Arrays golden = read_arrays(kGolden);
  Accumulators resumed;
  load(resumed, golden);
  EXPECT_EQ(resumed.msd.sample_count(), kCheckpointSamples);
  EXPECT_EQ(resumed.statistics.snapshots(), kCheckpointFrames);
  EXPECT_EQ(resumed.pair_correlation.snapshots(), kCheckpointFrames);
  EXPECT_EQ(resumed.tracker.frames(), kCheckpointFrames);
  EXPECT_EQ(arrays_text(saved(resumed)), arrays_text(golden));
}

TEST(AnalysisCheckpoint, ContinuesFromTheKeptCheckpointBitForBit) {
  Accumulators uninterrupted, resumed;
  to_the_end(uninterrupted);
  load(resumed, read_arrays(kGolden));
  resumed.msd_samples = kCheckpointSamples;
  resumed.frames = kCheckpointFrames;
  to_the_end(resumed);

  const MsdResult a = uninterrupted.msd.result(), b = resumed.msd.result();
  ASSERT_TRUE(std::isfinite(a.diffusivity));
  EXPECT_EQ(a.msd, b.msd);
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.diffusivity),
            std::bit_cast<std::uint64_t>(b.diffusivity));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.diffusivity_err),
            std::bit_cast<std::uint64_t>(b.diffusivity_err));

  EXPECT_EQ(uninterrupted.statistics.snapshots(), kFrames);
  EXPECT_EQ(uninterrupted.statistics.mean_vortex_size(), resumed.statistics.mean_vortex_size());
  EXPECT_EQ(std::vector<std::int64_t>(uninterrupted.statistics.size_histogram().begin(),
                                      uninterrupted.statistics.size_histogram().end()),
            std::vector<std::int64_t>(resumed.statistics.size_histogram().begin(),
                                      resumed.statistics.size_histogram().end()));

  const PairCorrelationResult g = uninterrupted.pair_correlation.result(),
                              h = resumed.pair_correlation.result();
  ASSERT_TRUE(std::isfinite(g.vortex_size));
  EXPECT_EQ(g.all_pairs, h.all_pairs);
  EXPECT_EQ(g.same_pairs, h.same_pairs);
  EXPECT_EQ(g.reference_snapshots, h.reference_snapshots);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(g.vortex_size),
            std::bit_cast<std::uint64_t>(h.vortex_size));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(g.vortex_size_err),
            std::bit_cast<std::uint64_t>(h.vortex_size_err));

  const VortexTrackResult r = uninterrupted.tracker.result(), q = resumed.tracker.result();
  ASSERT_GT(r.steps, 0);
  ASSERT_GT(r.merges + r.splits, 0);
  EXPECT_EQ(uninterrupted.tracker.track_table(), resumed.tracker.track_table());
  EXPECT_EQ(uninterrupted.tracker.steps(), resumed.tracker.steps());
  const std::vector<double> observed = uninterrupted.tracker.observations(),
                            observed_resumed = resumed.tracker.observations();
  ASSERT_EQ(observed.size(), observed_resumed.size());
  for (std::size_t k = 0; k < observed.size(); ++k)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(observed[k]),
              std::bit_cast<std::uint64_t>(observed_resumed[k]))
        << k;
  EXPECT_EQ(std::tuple(r.births, r.deaths, r.merges, r.splits),
            std::tuple(q.births, q.deaths, q.merges, q.splits));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(r.lifetime), std::bit_cast<std::uint64_t>(q.lifetime));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(r.step_rms), std::bit_cast<std::uint64_t>(q.step_rms));
}

TEST(AnalysisCheckpoint, RefusesArraysOfTheWrongSize) {
  const Arrays golden = read_arrays(kGolden);
  struct Damage {
    bool real;
    std::string key;
    std::string message;
  };
  for (const Damage& damage : {
           Damage{true, "analysis/msd/origin_dy", "MSD checkpoint: array sizes inconsistent"},
           Damage{false, "analysis/msd/layout", "MSD checkpoint: grain count, window"},
           Damage{true, "analysis/msd/sample_interval", "MSD checkpoint: sample interval"},
           Damage{false, "analysis/vortices/totals", "vortex statistics checkpoint: missing or"},
           Damage{false, "analysis/g/same_pairs", "g(r) checkpoint: array sizes inconsistent"},
           Damage{true, "analysis/g/bin_width", "g(r) checkpoint: bins, blocks"},
           Damage{false, "analysis/tracks/counters", "vortex tracks checkpoint: counters"},
           Damage{true, "analysis/tracks/member_last_y", "vortex tracks checkpoint: array sizes"},
           Damage{false, "analysis/tracks/layout", "vortex tracks checkpoint: grains or options"},
       }) {
    Arrays damaged = golden;
    if (damage.real) {
      damaged.reals.at(damage.key).push_back(0.0);
    } else {
      damaged.integers.at(damage.key).push_back(0);
    }
    Accumulators resumed;
    try {
      load(resumed, damaged);
      ADD_FAILURE() << damage.key << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(damage.message, 0), 0u) << e.what();
    }
  }
  Arrays missing = golden;
  missing.integers.erase("analysis/tracks/previous_grains");
  Accumulators resumed;
  EXPECT_THROW(load(resumed, missing), InputError);
}

}  // namespace
}  // namespace shearcell
