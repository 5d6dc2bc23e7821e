// Delaunay of one periodic Lees–Edwards frame of 14,560 grains: ours against CGAL's
// Delaunay_triangulation_2 (Epick) inserting the same real + ghost points as one range (CGAL
// sorts them spatially). Our timings include everything a frame costs (ghost images, spatial sort,
// soundness check, extraction); CGAL's only the insertion. A reused object of ours takes its ghost
// margin from the frame before, so its point sets are smaller than a new object's: CGAL's reused
// runs insert those same smaller sets. Run on one core, e.g.
//   taskset -c 0 bench_delaunay_cgal --benchmark_repetitions=5 --benchmark_report_aggregates_only
//
// The frame is a jittered triangular lattice (130 x 112 sites, spacing 1, each site shaken by up to
// +-0.15 per axis), standing for a dense polydisperse packing: disks of diameter 0.95 on it fill
// 82% of the cell. The box is sheared, offset = 0.37 L (0.41 L for the second frame).
//
// DelaunayFrame/{Update,Rebuild,CGAL}/<spacing in 1e-4 strain>: a sequence of frames a fixed
// strain apart, one frame per iteration: our repair by flips (PeriodicDelaunay::update), our
// rebuild (triangulate) and CGAL on the same real + ghost points as the rebuild. The frames start
// from an engine packing of 14,641 grains (bench_scene.h: packing 0.82, diameters 0.8-1.2 d) and
// move by a model of a flow at I = 0.1: the affine shear plus an uncorrelated Gaussian
// fluctuation of Delta gamma d per axis per frame (a fluctuating velocity of gamma_dot d).
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "bench/bench_scene.h"
#include "kernels/lees_edwards.h"
#include "src/analysis/delaunay.h"

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalDelaunay = CGAL::Delaunay_triangulation_2<Kernel>;

struct Frame {
  std::vector<double> x, y;
  shearcell::LeesEdwardsBox box;
};

Frame make_frame(unsigned seed, double offset_fraction) {
  constexpr int kColumns = 130, kRows = 112;
  Frame f;
  f.box.length = kColumns;
  f.box.height = kRows * std::sqrt(3.0) / 2.0;
  f.box.offset = offset_fraction * f.box.length;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> shake(-0.15, 0.15);
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kColumns; ++c) {
      double x = c + 0.5 * (r % 2) + shake(rng);
      double y = (r + 0.5) * std::sqrt(3.0) / 2.0 + shake(rng);
      double vx = 0.0;
      shearcell::wrap_into_cell(f.box, x, y, vx);
      f.x.push_back(x);
      f.y.push_back(y);
    }
  }
  return f;
}

const Frame& frame(int k) {
  static const Frame frames[2] = {make_frame(1, 0.37), make_frame(2, 0.41)};
  return frames[k];
}

std::vector<Kernel::Point_2> as_cgal(const shearcell::PeriodicDelaunay& dt) {
  std::vector<Kernel::Point_2> out;
  for (const shearcell::Point2 p : dt.extended_points()) out.emplace_back(p.x, p.y);
  return out;
}

// The real + ghost points a new object triangulates for frame k (its first margin), as CGAL
// points.
const std::vector<Kernel::Point_2>& extended_points(int k) {
  static const std::vector<Kernel::Point_2> points[2] = {
      [] {
        shearcell::PeriodicDelaunay dt;
        dt.triangulate(frame(0).x, frame(0).y, frame(0).box);
        return as_cgal(dt);
      }(),
      [] {
        shearcell::PeriodicDelaunay dt;
        dt.triangulate(frame(1).x, frame(1).y, frame(1).box);
        return as_cgal(dt);
      }()};
  return points[k];
}

// The points a reused object triangulates for frame k once frames alternate: the margin then comes
// from the previous frame and is thinner, so CGAL's reused runs get the same, smaller, sets.
const std::vector<Kernel::Point_2>& reused_extended_points(int k) {
  static const std::array<std::vector<Kernel::Point_2>, 2> points = [] {
    shearcell::PeriodicDelaunay dt;
    std::array<std::vector<Kernel::Point_2>, 2> out;
    for (int round = 0; round < 3; ++round) {
      for (int f = 0; f < 2; ++f) {
        dt.triangulate(frame(f).x, frame(f).y, frame(f).box);
        out[f] = as_cgal(dt);
      }
    }
    return out;
  }();
  return points[k];
}

// A new object per frame: every buffer is allocated inside the timed loop.
void BM_PeriodicDelaunay_FirstFrame(benchmark::State& state) {
  const Frame& f = frame(0);
  for (auto _ : state) {
    shearcell::PeriodicDelaunay dt;
    benchmark::DoNotOptimize(dt.triangulate(f.x, f.y, f.box).size());
  }
  state.counters["grains"] = static_cast<double>(f.x.size());
  state.counters["points"] = static_cast<double>(extended_points(0).size());
}

// One object, frames alternating: buffers reused, as in a run.
void BM_PeriodicDelaunay_ReusedFrame(benchmark::State& state) {
  shearcell::PeriodicDelaunay dt;
  dt.triangulate(frame(0).x, frame(0).y, frame(0).box);
  dt.triangulate(frame(1).x, frame(1).y, frame(1).box);
  int k = 0;
  for (auto _ : state) {
    const Frame& f = frame(k);
    k ^= 1;
    benchmark::DoNotOptimize(dt.triangulate(f.x, f.y, f.box).size());
  }
  state.counters["points"] = static_cast<double>(dt.extended_points().size());
}

// CGAL on the same real + ghost point set (ghost generation not timed), range insert.
void BM_Cgal_FirstFrame(benchmark::State& state) {
  const std::vector<Kernel::Point_2>& points = extended_points(0);
  for (auto _ : state) {
    CgalDelaunay dt;
    dt.insert(points.begin(), points.end());
    benchmark::DoNotOptimize(dt.number_of_faces());
  }
  state.counters["points"] = static_cast<double>(points.size());
}

// CGAL reusing one object: clear() and insert the next frame, the same points as ours above.
void BM_Cgal_ReusedFrame(benchmark::State& state) {
  CgalDelaunay dt;
  int k = 0;
  for (auto _ : state) {
    dt.clear();
    dt.insert(reused_extended_points(k).begin(), reused_extended_points(k).end());
    k ^= 1;
    benchmark::DoNotOptimize(dt.number_of_faces());
  }
  state.counters["points"] = static_cast<double>(reused_extended_points(1).size());
}

// Our planar triangulation of the same real + ghost set: the core alone, without the periodic
// ghosts, soundness check and extraction.
void BM_Delaunay2D_SameExtendedPoints(benchmark::State& state) {
  std::vector<double> x, y;
  for (const Kernel::Point_2& p : extended_points(0)) {
    x.push_back(p.x());
    y.push_back(p.y());
  }
  shearcell::Delaunay2D dt;
  for (auto _ : state) {
    dt.triangulate(x, y);
    benchmark::DoNotOptimize(dt.triangles().size());
  }
}

BENCHMARK(BM_PeriodicDelaunay_FirstFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Cgal_FirstFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PeriodicDelaunay_ReusedFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Cgal_ReusedFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Delaunay2D_SameExtendedPoints)->Unit(benchmark::kMillisecond);

// ----- frame sequences --------------------------------------------------------------------------

constexpr int kSequenceFrames = 32;
constexpr std::int64_t kSequenceGrains = 14641;

struct Sequence {
  std::vector<Frame> frames;
  std::vector<std::vector<Kernel::Point_2>> extended;  // each frame's real + ghost points
  double fallbacks = 0.0, flips = 0.0;                 // per frame, over the sequence
};

// kSequenceFrames + 1 frames `strain` apart (see the file comment); frame 0 is the packing.
const Sequence& sequence(std::int64_t spacing) {
  static std::map<std::int64_t, Sequence> cache;
  auto it = cache.find(spacing);
  if (it != cache.end()) return it->second;
  const double strain = 1e-4 * static_cast<double>(spacing);
  const shearcell::Simulation& sim =
      shearcell::bench::packing(kSequenceGrains, false, shearcell::Precision::Double);
  Sequence s;
  Frame f;
  f.box = sim.box;
  f.box.shear_rate = 0.0;
  f.x.assign(sim.grains.x.begin(), sim.grains.x.begin() + kSequenceGrains);
  f.y.assign(sim.grains.y.begin(), sim.grains.y.begin() + kSequenceGrains);
  std::mt19937_64 rng(static_cast<std::uint64_t>(spacing));
  std::normal_distribution<double> fluctuation(0.0, strain);  // Delta gamma d, d = 1
  s.frames.push_back(f);
  for (int k = 0; k < kSequenceFrames; ++k) {
    f.box.offset += strain * f.box.height;
    f.box.offset -= f.box.length * std::floor(f.box.offset / f.box.length);
    if (f.box.offset >= f.box.length) f.box.offset = 0.0;
    for (std::size_t g = 0; g < f.x.size(); ++g) {
      double x = f.x[g] + strain * (f.y[g] - 0.5 * f.box.height) + fluctuation(rng);
      double y = f.y[g] + fluctuation(rng);
      double vx = 0.0;
      shearcell::wrap_into_cell(f.box, x, y, vx);
      f.x[g] = x;
      f.y[g] = y;
    }
    s.frames.push_back(f);
  }
  shearcell::PeriodicDelaunay dt;
  for (const Frame& frame : s.frames) {
    dt.triangulate(frame.x, frame.y, frame.box);
    s.extended.push_back(as_cgal(dt));
  }
  shearcell::PeriodicDelaunay repaired;
  repaired.update(s.frames[0].x, s.frames[0].y, s.frames[0].box);
  for (int k = 1; k <= kSequenceFrames; ++k) {
    const Frame& frame = s.frames[k];
    s.fallbacks += repaired.update(frame.x, frame.y, frame.box);
    s.flips += static_cast<double>(repaired.flips());
  }
  s.fallbacks /= kSequenceFrames;
  s.flips /= kSequenceFrames;
  return cache.emplace(spacing, std::move(s)).first->second;
}

void add_counters(benchmark::State& state, const Sequence& s) {
  state.counters["grains"] = static_cast<double>(kSequenceGrains);
  state.counters["flips"] = s.flips;
  state.counters["fallbacks"] = s.fallbacks;
}

// Frame after frame along the sequence; at its end the object is taken back to frame 0 untimed.
void BM_DelaunayFrame_Update(benchmark::State& state) {
  const Sequence& s = sequence(state.range(0));
  shearcell::PeriodicDelaunay dt;
  dt.update(s.frames[0].x, s.frames[0].y, s.frames[0].box);
  int k = 1;
  for (auto _ : state) {
    const Frame& f = s.frames[k];
    benchmark::DoNotOptimize(dt.update(f.x, f.y, f.box));
    if (++k > kSequenceFrames) {
      state.PauseTiming();
      dt.triangulate(s.frames[0].x, s.frames[0].y, s.frames[0].box);
      dt.update(s.frames[0].x, s.frames[0].y, s.frames[0].box);
      k = 1;
      state.ResumeTiming();
    }
  }
  add_counters(state, s);
}

void BM_DelaunayFrame_Rebuild(benchmark::State& state) {
  const Sequence& s = sequence(state.range(0));
  shearcell::PeriodicDelaunay dt;
  dt.triangulate(s.frames[0].x, s.frames[0].y, s.frames[0].box);
  int k = 1;
  for (auto _ : state) {
    const Frame& f = s.frames[k];
    benchmark::DoNotOptimize(dt.triangulate(f.x, f.y, f.box).size());
    if (++k > kSequenceFrames) k = 1;
  }
  add_counters(state, s);
}

void BM_DelaunayFrame_CGAL(benchmark::State& state) {
  const Sequence& s = sequence(state.range(0));
  CgalDelaunay dt;
  int k = 1;
  for (auto _ : state) {
    dt.clear();
    dt.insert(s.extended[k].begin(), s.extended[k].end());
    benchmark::DoNotOptimize(dt.number_of_faces());
    if (++k > kSequenceFrames) k = 1;
  }
  add_counters(state, s);
}

// Spacings in 1e-4 strain: 0.001 and 0.01 (the targets), then a sweep to where rebuilding wins.
void frame_spacings(benchmark::internal::Benchmark* b) {
  for (const std::int64_t spacing : {10, 100, 300, 500, 700, 1000, 2000, 5000}) b->Arg(spacing);
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_DelaunayFrame_Update)->Name("DelaunayFrame/Update")->Apply(frame_spacings);
BENCHMARK(BM_DelaunayFrame_Rebuild)->Name("DelaunayFrame/Rebuild")->Apply(frame_spacings);
BENCHMARK(BM_DelaunayFrame_CGAL)->Name("DelaunayFrame/CGAL")->Apply(frame_spacings);

}  // namespace

BENCHMARK_MAIN();
