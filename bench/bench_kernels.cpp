// Google Benchmark suite of the engine's kernels on the LAMMPS reference scene (bench_scene.h):
// the pair pass (frictional / frictionless, double / mixed), the neighbour build, the re-sort, the
// grain pass (integrate) and the full step, at N = 400, 1,600, 14,641 and 58,000 (where the state
// no longer fits in L2: the flat-cost target; the full step at 3,200 too), each on 1 and 2 OpenMP
// threads, held in one region for the whole measurement as the run driver holds them for its
// steps (ThreadTeam::hold). Counters:
// particle_steps/s (grains processed per second of the measured kernel: for a step kernel this is
// the figure LAMMPS prints as timesteps/s x N), contacts/s and pairs/s.
//
//   bench_kernels --benchmark_format=json --benchmark_filter=FullStep
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "bench/bench_scene.h"
#include "kernels/integrate.h"
#include "kernels/pair_loop.h"
#include "src/engine/kernel_arguments.h"
#include "src/engine/parallel_passes.h"
#include "src/engine/thread_team.h"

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

/// The pair pass as the engine's step runs it (parallel_passes.h), reading the grain view the
/// grain pass left (prepared once here by recompute_forces).
template <class Law, class Real, bool kSample>
PairSums pair_pass(Simulation& sim, PassScratch& scratch) {
  Grains& g = sim.grains;
  NeighborList& l = sim.list;
  return run_pair_pass_units<Law, Real, kSample>(
      sim.box, sim.parameters().law, sim.parameters().dt, pair_force_input(g, l),
      pair_force_output(l), segment_sums(l), l.row_start.data(), g.size(), scratch);
}

// Args: {N, threads}.
template <class Law, class Real, bool kSample = false>
void BM_PairForces(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(1));
  omp_set_num_threads(threads);
  const bool friction = Law::kFriction;
  const Precision precision = std::is_same_v<Real, float> ? Precision::Mixed : Precision::Double;
  Simulation sim = packing(state.range(0), friction, precision);
  sim.sync_velocity_estimates();  // the packing's last step left them in the grain view
  sim.recompute_forces();         // writes the grain view
  PassScratch scratch;
  ThreadTeam::shared().hold(threads, [&] {
    for (auto _ : state) {
      PairSums s = pair_pass<Law, Real, kSample>(sim, scratch);
      benchmark::DoNotOptimize(s);
      benchmark::ClobberMemory();
    }
  });
  set_counters(state, sim, static_cast<double>(sim.grains.size()));
}

// The grain pass alone as the engine runs it (parallel_passes.h), on a state that is restored
// every 16 calls so the grains do not drift off under the frozen forces (a frictional pass adds
// the far terms to the near sums in place, so those grow by them at every call until restored).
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
  PassScratch scratch;
  ThreadTeam::shared().hold(threads, [&] {
    for (auto _ : state) {
      if (++calls % 16 == 0) {
        state.PauseTiming();
        g = start.grains;  // same sizes: the arrays keep their addresses
        l.near_fx = start.list.near_fx;
        l.near_fy = start.list.near_fy;
        l.near_ft = start.list.near_ft;
        state.ResumeTiming();
      }
      max_u2 =
          run_grain_pass_units<kFriction, false>(c, in, s, n, scratch).max_skin_displacement_sq;
      benchmark::DoNotOptimize(max_u2);
    }
  });
  set_counters(state, sim, static_cast<double>(n));
}

// A list build without re-sorting (the common rebuild), and with it.
template <bool kSort>
void BM_NeighborBuild(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(1));
  omp_set_num_threads(threads);
  Simulation sim = packing(state.range(0), true, Precision::Double);
  ThreadTeam::shared().hold(threads, [&] {
    for (auto _ : state) {
      sim.list.build(sim.grains, sim.box, sim.parameters().law, kSort);
      benchmark::DoNotOptimize(sim.list.pair_i.data());
    }
  });
  set_counters(state, sim, static_cast<double>(sim.grains.size()));
}

// The full step as the run driver calls it: grain pass, rebuild check (and the rebuilds and
// re-sorts it triggers), pair pass, stress samples every fourth step.
template <bool kFriction, Precision kPrecision>
void BM_FullStep(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(1));
  omp_set_num_threads(threads);
  Simulation sim = packing(state.range(0), kFriction, kPrecision);
  const std::int64_t builds = sim.list.builds;
  ThreadTeam::shared().hold(threads, [&] {
    for (auto _ : state) sim.advance();
  });
  set_counters(state, sim, static_cast<double>(sim.grains.size()));
  state.counters["steps_per_build"] =
      static_cast<double>(state.iterations()) /
      static_cast<double>(std::max<std::int64_t>(1, sim.list.builds - builds));
}

// Bytes of the arrays one step reads or writes, per grain: the grain arrays the grain pass reads
// or advances (not the ones only a sample, a build or an output reads), the list with its
// springs, the segment sums, the far records and the grain view.
double step_bytes_per_grain(const Simulation& sim) {
  const Grains& g = sim.grains;
  const NeighborList& l = sim.list;
  auto bytes = [](const auto& a) { return static_cast<double>(a.size() * sizeof(a[0])); };
  double total = 0;
  for (const auto* a : {&g.x, &g.y, &g.vx, &g.vy, &g.omega, &g.radius, &g.inv_mass, &g.inv_inertia,
                        &g.skin_ux, &g.skin_uy, &g.displacement_y})
    total += bytes(*a);
  total += bytes(l.pair_i) + bytes(l.pair_j) + bytes(l.damping) + bytes(l.spring) +
           bytes(l.contact_distance) + bytes(l.row_start) + bytes(l.pair_slot);
  total += bytes(l.near_fx) + bytes(l.near_fy) + bytes(l.near_ft);
  total += bytes(l.far_force) + bytes(l.far_start) + bytes(l.far_grain) + bytes(l.far_slot);
  total += bytes(l.grain_view);
  return total / static_cast<double>(g.size());
}

// The full step on one thread over a wider range of N than FullStep: where its cost per grain
// leaves the caches (docs/performance.md, "The flat cost per grain-step against N"). Counters:
// the cost per grain-step and the step's working set, per grain and in all.
void BM_FlatCost(benchmark::State& state) {
  omp_set_num_threads(1);
  Simulation sim = packing(state.range(0), true, Precision::Double);
  for (auto _ : state) sim.advance();
  set_counters(state, sim, static_cast<double>(sim.grains.size()));
  const double n = static_cast<double>(sim.grains.size());
  // Seconds per grain-step (printed with an SI prefix: 14.9n is 14.9 ns).
  state.counters["time_per_grain_step"] =
      benchmark::Counter(n * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  const double bytes_per_grain = step_bytes_per_grain(sim);
  state.counters["step_bytes_per_grain"] = bytes_per_grain;
  state.counters["step_MB"] = bytes_per_grain * n / 1e6;
}

// What starting the threads on a pass costs, with an empty job: a job posted to the threads of a
// hold (ThreadTeam::run inside ThreadTeam::hold) against an OpenMP region per job (the launch
// that thread_team.h explains avoiding).
void BM_LaunchTeam(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  ThreadTeam& team = ThreadTeam::shared();
  std::atomic<int> ran{0};
  team.hold(threads, [&] {
    for (auto _ : state)
      team.run(threads, [&](int) { ran.fetch_add(1, std::memory_order_relaxed); });
  });
  benchmark::DoNotOptimize(ran.load());
}
void BM_LaunchOpenMP(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  std::atomic<int> ran{0};
  for (auto _ : state) {
#pragma omp parallel num_threads(threads)
    ran.fetch_add(1, std::memory_order_relaxed);
  }
  benchmark::DoNotOptimize(ran.load());
}
BENCHMARK(BM_LaunchTeam)->Name("Launch/Team")->Arg(2)->ArgName("threads")->UseRealTime();
BENCHMARK(BM_LaunchOpenMP)->Name("Launch/OpenMP")->Arg(2)->ArgName("threads")->UseRealTime();

void kernel_sizes(benchmark::internal::Benchmark* b) {
  for (std::int64_t threads : {1, 2})
    for (std::int64_t n : {400, 1600, 14641, 58000}) b->Args({n, threads});
  b->ArgNames({"N", "threads"});
  b->Unit(benchmark::kMicrosecond);
  b->UseRealTime();
}

void step_sizes(benchmark::internal::Benchmark* b) {
  for (std::int64_t threads : {1, 2})
    for (std::int64_t n : {400, 1600, 3200, 14641, 58000}) b->Args({n, threads});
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
// Packings of 90,000 and 150,000 grains take 15-30 s each to build.
BENCHMARK(BM_FlatCost)
    ->Name("FlatCost/Frictional/Double")
    ->ArgName("N")
    ->Arg(1600)
    ->Arg(5000)
    ->Arg(14641)
    ->Arg(25000)
    ->Arg(40000)
    ->Arg(58000)
    ->Arg(90000)
    ->Arg(150000)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace
}  // namespace shearcell::bench

BENCHMARK_MAIN();
