// Google Benchmark suite of the engine's kernels on the LAMMPS reference scene (bench_scene.h):
// the pair pass (frictional / frictionless, double / mixed), the neighbour build, the re-sort, the
// grain pass (integrate) and the full step, at N = 400, 1,600 and 14,641 (and 58,000 for the full
// step), each on 1 and 2 OpenMP threads. Counters: particle_steps/s (grains processed per second
// of the measured kernel: for a step kernel this is the figure LAMMPS prints as timesteps/s x N),
// contacts/s and pairs/s.
//
//   bench_kernels --benchmark_format=json --benchmark_filter=FullStep
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "bench/bench_scene.h"
#include "kernels/integrate.h"
#include "kernels/pair_forces.h"
#include "src/engine/kernel_arguments.h"

namespace shearcell::bench {
namespace {

void set_counters(benchmark::State& state, const Simulation& sim, double grains_per_iteration) {
  const double iterations = static_cast<double>(state.iterations());
  state.counters["particle_steps/s"] =
      benchmark::Counter(grains_per_iteration * iterations, benchmark::Counter::kIsRate);
  state.counters["contacts/s"] = benchmark::Counter(
      static_cast<double>(touching_pairs(sim)) * iterations, benchmark::Counter::kIsRate);
  state.counters["pairs/s"] = benchmark::Counter(static_cast<double>(sim.list.pairs()) * iterations,
                                                 benchmark::Counter::kIsRate);
  state.counters["grains"] = static_cast<double>(sim.grains.size());
  state.counters["pairs_per_grain"] =
      static_cast<double>(sim.list.pairs()) / static_cast<double>(sim.grains.size());
  state.counters["threads"] = omp_get_max_threads();
}

/// The engine's static split of [0, n) (simulation.cpp): blocks of 16 per thread.
std::pair<std::size_t, std::size_t> engine_chunk(std::size_t n, int t, int threads) {
  const std::size_t blocks = (n + 15) / 16;
  return {std::min(n, blocks * t / threads * 16), std::min(n, blocks * (t + 1) / threads * 16)};
}

/// The pair pass as the engine's step runs it: the kernel over per-thread runs of force segments
/// (with the near sums), reading the grain view the grain pass left (prepared once here by
/// recompute_forces).
template <class Law, class Real, bool kSample>
PairSums pair_pass(Simulation& sim) {
  Grains& g = sim.grains;
  NeighborList& l = sim.list;
  const PairForceInput in = pair_force_input(g, l);
  const PairForceOutput out = pair_force_output(l);
  const SegmentSums sums = segment_sums(l);
  const int threads = omp_get_max_threads();
  const std::size_t n = g.size();
  PairSums total;
#pragma omp parallel num_threads(threads)
  {
    const auto [first, last] =
        segment_share(l.row_start.data(), n, omp_get_thread_num(), omp_get_num_threads());
    const PairSums s = compute_segment_forces<Law, Real, kSample>(
        sim.box, sim.parameters().law, sim.parameters().dt, in, out, l.row_start.data(), n, first,
        last, sums);
#pragma omp critical
    total += s;
  }
  return total;
}

// Args: {N, threads}.
template <class Law, class Real, bool kSample = false>
void BM_PairForces(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  const bool friction = Law::kFriction;
  const Precision precision = std::is_same_v<Real, float> ? Precision::Mixed : Precision::Double;
  Simulation sim = packing(state.range(0), friction, precision);
  sim.recompute_forces();  // writes the grain view
  for (auto _ : state) {
    PairSums s = pair_pass<Law, Real, kSample>(sim);
    benchmark::DoNotOptimize(s);
    benchmark::ClobberMemory();
  }
  set_counters(state, sim, static_cast<double>(sim.grains.size()));
}

// The grain pass alone: the engine's kernel over the engine's per-thread chunks, on a state that
// is restored every 256 calls so the grains do not drift off under the frozen forces.
template <bool kFriction>
void BM_Integrate(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(1));
  omp_set_num_threads(threads);
  const Simulation& start = packing(state.range(0), kFriction, Precision::Double);
  Simulation sim = start;
  Grains& g = sim.grains;
  NeighborList& l = sim.list;
  LeesEdwardsBox after = sim.box;
  after.offset += sim.box.shear_rate * sim.box.height * sim.parameters().dt;
  const GrainPassControl c{sim.box, after, sim.parameters().dt, 1.0, 1.0, 1.0};
  const GrainPassInput in = grain_pass_input(g, l);
  const GrainPassState s = grain_pass_state(g, l);  // writes the grain view, as the engine's does
  const std::size_t n = g.size();
  std::int64_t calls = 0;
  double max_u2 = 0;
  for (auto _ : state) {
    if (++calls % 256 == 0) {
      state.PauseTiming();
      g = start.grains;  // same sizes: the arrays keep their addresses
      state.ResumeTiming();
    }
#pragma omp parallel num_threads(threads) reduction(max : max_u2)
    {
      const int t = omp_get_thread_num();
      const auto [lo, hi] = engine_chunk(n, t, omp_get_num_threads());
      max_u2 = std::max(
          max_u2, integrate_grains<kFriction, false>(c, in, s, lo, hi).max_skin_displacement_sq);
    }
    benchmark::DoNotOptimize(max_u2);
  }
  set_counters(state, sim, static_cast<double>(n));
}

// A list build without re-sorting (the common rebuild), and with it.
template <bool kSort>
void BM_NeighborBuild(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  Simulation sim = packing(state.range(0), true, Precision::Double);
  for (auto _ : state) {
    sim.list.build(sim.grains, sim.box, sim.parameters().law, kSort);
    benchmark::DoNotOptimize(sim.list.pair_i.data());
  }
  set_counters(state, sim, static_cast<double>(sim.grains.size()));
}

// The full step as the run driver calls it: grain pass, rebuild check (and the rebuilds and
// re-sorts it triggers), pair pass, stress samples every fourth step.
template <bool kFriction, Precision kPrecision>
void BM_FullStep(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
  Simulation sim = packing(state.range(0), kFriction, kPrecision);
  const std::int64_t builds = sim.list.builds;
  for (auto _ : state) sim.advance();
  set_counters(state, sim, static_cast<double>(sim.grains.size()));
  state.counters["steps_per_build"] =
      static_cast<double>(state.iterations()) /
      static_cast<double>(std::max<std::int64_t>(1, sim.list.builds - builds));
}

void kernel_sizes(benchmark::internal::Benchmark* b) {
  for (std::int64_t threads : {1, 2})
    for (std::int64_t n : {400, 1600, 14641}) b->Args({n, threads});
  b->ArgNames({"N", "threads"});
  b->Unit(benchmark::kMicrosecond);
  b->UseRealTime();
}

void step_sizes(benchmark::internal::Benchmark* b) {
  for (std::int64_t threads : {1, 2})
    for (std::int64_t n : {400, 1600, 14641, 58000}) b->Args({n, threads});
  b->ArgNames({"N", "threads"});
  b->Unit(benchmark::kMicrosecond);
  b->UseRealTime();
}

BENCHMARK(BM_PairForces<FrictionalLaw, double>)
    ->Name("PairForces/Frictional/Double")
    ->Apply(kernel_sizes);
BENCHMARK(BM_PairForces<FrictionalLaw, float>)
    ->Name("PairForces/Frictional/Mixed")
    ->Apply(kernel_sizes);
BENCHMARK(BM_PairForces<FrictionlessLaw, double>)
    ->Name("PairForces/Frictionless/Double")
    ->Apply(kernel_sizes);
BENCHMARK(BM_PairForces<FrictionlessLaw, float>)
    ->Name("PairForces/Frictionless/Mixed")
    ->Apply(kernel_sizes);
// The stress-sampling variant (one step in sample_interval).
BENCHMARK(BM_PairForces<FrictionalLaw, double, true>)
    ->Name("PairForces/Frictional/Double/Sampled")
    ->Apply(kernel_sizes);
BENCHMARK(BM_Integrate<true>)->Name("Integrate/Frictional")->Apply(kernel_sizes);
BENCHMARK(BM_Integrate<false>)->Name("Integrate/Frictionless")->Apply(kernel_sizes);
BENCHMARK(BM_NeighborBuild<false>)->Name("NeighborBuild")->Apply(kernel_sizes);
BENCHMARK(BM_NeighborBuild<true>)->Name("NeighborBuild/Sort")->Apply(kernel_sizes);
BENCHMARK(BM_FullStep<true, Precision::Double>)
    ->Name("FullStep/Frictional/Double")
    ->Apply(step_sizes);
BENCHMARK(BM_FullStep<true, Precision::Mixed>)
    ->Name("FullStep/Frictional/Mixed")
    ->Apply(step_sizes);
BENCHMARK(BM_FullStep<false, Precision::Double>)
    ->Name("FullStep/Frictionless/Double")
    ->Apply(step_sizes);

}  // namespace
}  // namespace shearcell::bench

BENCHMARK_MAIN();
