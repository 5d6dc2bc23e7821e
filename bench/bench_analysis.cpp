// Analysis costs at the paper's largest size (~14,600 grains, H/d ~ 120): vortex detection per
// snapshot (budget ~2 ms on one core), g(r) accumulation per reference snapshot (all pairs) on 1
// and 2 threads and per snapshot between references (pairs within 6 d), and MSD add_sample (mean
// over a full window, and the worst sample, which completes every lag).
//
// The packing is a shaken triangular lattice of 122 x 120 grains in a Lees–Edwards cell with a
// whole-spacing offset, so its triangulation can be built by hand (this keeps the Delaunay cost
// out of these figures); velocities are the streaming profile plus noise, which jams about a
// quarter of the triangles.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "src/analysis/msd.h"
#include "src/analysis/pair_correlation.h"
#include "src/analysis/vortices.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace shearcell {
namespace {

struct Scene {
  LeesEdwardsBox box;
  std::vector<double> x, y, vx, vy;
  PeriodicTriangulation triangulation;
};

const Scene& scene() {
  static const Scene built = [] {
    constexpr int kColumns = 122, kRows = 120, kOffsetColumns = 7;
    Scene s;
    const double row_height = std::sqrt(3.0) / 2.0;
    s.box = {double{kColumns}, kRows * row_height, double{kOffsetColumns}, 0.01};
    std::mt19937_64 generator(42);
    std::uniform_real_distribution<double> shake(-0.1, 0.1);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (int r = 0; r < kRows; ++r) {
      for (int i = 0; i < kColumns; ++i) {
        double x = i + 0.5 * (r % 2) + shake(generator);
        x -= kColumns * std::floor(x / kColumns);
        const double y = (r + 0.5) * row_height + shake(generator);
        s.x.push_back(x);
        s.y.push_back(y);
        s.vx.push_back(streaming_velocity(s.box, y) + noise(generator));
        s.vy.push_back(noise(generator));
      }
    }
    const auto grain = [&](int r, int i) {
      if (r == kRows) {  // row 0 seen above the cell, shifted by the offset
        r = 0;
        i -= kOffsetColumns;
      }
      return static_cast<std::int32_t>(r * kColumns + ((i % kColumns) + kColumns) % kColumns);
    };
    auto& t = s.triangulation;
    for (int r = 0; r < kRows; ++r) {
      for (int i = 0; i < kColumns; ++i) {
        const int up = r % 2 == 0 ? 0 : 1;  // column of the up-left neighbour, relative to i
        t.triangles.push_back({grain(r, i), grain(r, i + 1), grain(r + 1, i + up)});
        t.triangles.push_back({grain(r, i), grain(r + 1, i + up), grain(r + 1, i + up - 1)});
      }
    }
    // Neighbours from shared vertex pairs: across the edge (a, b) opposite vertex k lies the other
    // triangle around a that also has b.
    std::vector<std::vector<std::pair<std::int32_t, int>>> by_vertex(s.x.size());
    t.neighbors.assign(t.triangles.size(), {-1, -1, -1});
    for (std::size_t tri = 0; tri < t.triangles.size(); ++tri) {
      for (int k = 0; k < 3; ++k) {
        by_vertex[t.triangles[tri][k]].push_back({static_cast<std::int32_t>(tri), k});
      }
    }
    for (std::size_t tri = 0; tri < t.triangles.size(); ++tri) {
      for (int k = 0; k < 3; ++k) {
        const std::int32_t a = t.triangles[tri][(k + 1) % 3], b = t.triangles[tri][(k + 2) % 3];
        for (const auto& [other, slot] : by_vertex[a]) {
          if (other == static_cast<std::int32_t>(tri)) continue;
          const auto& v = t.triangles[other];
          if (v[0] == b || v[1] == b || v[2] == b) t.neighbors[tri][k] = other;
        }
      }
    }
    return s;
  }();
  return built;
}

void set_threads(int threads) {
#ifdef _OPENMP
  omp_set_num_threads(threads);
#else
  (void)threads;
#endif
}

void BM_VortexDetect(benchmark::State& state) {
  const Scene& s = scene();
  set_threads(1);
  VortexDetector detector;
  for (auto _ : state) {
    benchmark::DoNotOptimize(detector.detect(s.x, s.y, s.vx, s.vy, s.box, s.triangulation));
  }
  state.counters["grains"] = static_cast<double>(s.x.size());
  state.counters["vortices"] = static_cast<double>(detector.vortex_count());
  state.counters["jammed_fraction"] =
      static_cast<double>(detector.jammed_count()) / static_cast<double>(s.triangulation.size());
  state.counters["grains_in_vortices"] = detector.fraction_in_vortices();
}
BENCHMARK(BM_VortexDetect)->Unit(benchmark::kMillisecond)->Repetitions(5);

void BM_PairCorrelationSnapshot(benchmark::State& state) {
  const Scene& s = scene();
  VortexDetector detector;
  detector.detect(s.x, s.y, s.vx, s.vy, s.box, s.triangulation);
  PairCorrelationOptions options;
  options.r_max = 0.5 * std::min(s.box.length, s.box.height);
  PairCorrelationAccumulator accumulator(options);
  set_threads(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    accumulator.add_snapshot(s.x, s.y, s.box, detector.vortex_sets());
  }
  set_threads(1);
  const double pairs = 0.5 * static_cast<double>(s.x.size()) * static_cast<double>(s.x.size() - 1);
  state.counters["pairs_per_s"] =
      benchmark::Counter(pairs, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bins"] = static_cast<double>(accumulator.bin_count());
}
BENCHMARK(BM_PairCorrelationSnapshot)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(5);

// A snapshot between references: the same-vortex pairs and the all-pairs counts within the
// exact range (6 d, from the cell list) only, as the online analysis does for most snapshots.
void BM_PairCorrelationNearSnapshot(benchmark::State& state) {
  const Scene& s = scene();
  VortexDetector detector;
  detector.detect(s.x, s.y, s.vx, s.vy, s.box, s.triangulation);
  PairCorrelationOptions options;
  options.r_max = 0.5 * std::min(s.box.length, s.box.height);
  options.exact_within = 6.0;
  options.reference_every = std::int64_t{1} << 40;
  options.expected_snapshots = std::int64_t{1} << 40;
  PairCorrelationAccumulator accumulator(options);
  set_threads(1);
  accumulator.add_snapshot(s.x, s.y, s.box, detector.vortex_sets());  // the one reference
  for (auto _ : state) {
    accumulator.add_snapshot(s.x, s.y, s.box, detector.vortex_sets());
  }
}
BENCHMARK(BM_PairCorrelationNearSnapshot)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(5);

// Mean cost per sample over one whole window: T = 25 / gamma_dot with gamma_dot = 0.01 and
// dt_s = 0.06 (about one contact time): M = 41,667 samples, origins every 209, 47 lags.
void BM_MsdAddSampleWindowMean(benchmark::State& state) {
  const Scene& s = scene();
  set_threads(static_cast<int>(state.range(0)));
  MsdOptions options{.sample_interval = 0.06, .window_length = 2500.0, .shear_rate = 0.01};
  MsdAccumulator msd(s.x.size(), options);
  std::vector<double> dy(s.x.size(), 0.0);
  std::mt19937_64 generator(1);
  std::normal_distribution<double> step(0.0, 0.01);
  for (auto& d : dy) d = step(generator);
  std::int64_t n = 0;
  for (auto _ : state) {
    // A cheap drift keeps every sample distinct without timing a random generator.
    dy[static_cast<std::size_t>(n) % dy.size()] += 0.01;
    msd.add_sample(static_cast<double>(n) * options.sample_interval, dy);
    ++n;
  }
  set_threads(1);
  state.counters["lags"] = static_cast<double>(msd.lag_samples().size());
  state.counters["origin_stride"] = static_cast<double>(msd.origin_stride());
}
BENCHMARK(BM_MsdAddSampleWindowMean)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(41667)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// The worst sample: origins every sample (a window of 150 samples), so sample 150 completes all of
// its 23 lags. The accumulator is restored outside the timing before each call.
void BM_MsdAddSampleWorst(benchmark::State& state) {
  const Scene& s = scene();
  set_threads(static_cast<int>(state.range(0)));
  MsdOptions options{.sample_interval = 0.06, .window_length = 9.0, .shear_rate = 1.0};
  MsdAccumulator primed(s.x.size(), options);
  std::vector<double> dy(s.x.size(), 0.0);
  for (std::int64_t n = 0; n < 150; ++n) {
    dy[static_cast<std::size_t>(n)] += 0.1;
    primed.add_sample(static_cast<double>(n) * options.sample_interval, dy);
  }
  for (auto _ : state) {
    state.PauseTiming();
    MsdAccumulator msd = primed;
    state.ResumeTiming();
    msd.add_sample(150.0 * options.sample_interval, dy);
    benchmark::DoNotOptimize(msd.sample_count());
  }
  set_threads(1);
  state.counters["pairs"] = static_cast<double>(primed.lag_samples().size());
}
BENCHMARK(BM_MsdAddSampleWorst)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime()
    ->Repetitions(5);

}  // namespace
}  // namespace shearcell

BENCHMARK_MAIN();
