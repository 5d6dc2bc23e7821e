// Where a two-thread step loses: the step's two passes on the reference packing (bench_scene.h),
// split at one fixed cut (the pair pass's balanced share boundary, for both passes, no stealing),
// timed unit by unit on one thread and on two. Each unit's best time over the steps, per thread,
// shows what running beside the other thread adds to each unit; each unit's count of pairs
// that join the two threads' grains (a pair's i and j on different sides of the cut) shows what
// that extra follows. Also: when each thread starts a pass after the launch, and how long the
// launch returns after each thread ends.
//
//   pass_split [N] [steps] [--units]      (defaults 14641 80; --units: the per-unit table)
//
// Times in microseconds (steady_clock, about 20 ns a reading). The grains move, but the list is
// not rebuilt (no skin check) and the cell's offset stands still: keep `steps` below about 100,
// within which the reference scene needs no rebuild.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "bench/bench_scene.h"
#include "src/engine/kernel_arguments.h"
#include "src/engine/parallel_passes.h"
#include "src/engine/thread_team.h"

namespace shearcell::bench {
namespace {

/// Nanoseconds on the steady clock.
std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct SplitTimes {
  std::vector<double> grain_unit, pair_unit;  // best time per unit (ns)
  double grain_wall = 0, pair_wall = 0;       // median per pass (ns)
  double start[2][2] = {}, tail[2][2] = {};   // [pass][thread], medians (ns)
};

SplitTimes run_split(const Simulation& base, int threads, std::size_t cut, int steps) {
  Simulation sim = base;
  Grains& g = sim.grains;
  NeighborList& l = sim.list;
  const std::size_t n = g.size(), units = force_segment_count(n);
  const GrainPassControl control{sim.box, sim.box, sim.parameters().dt, 1.0, 1.0, 1.0};
  const GrainPassInput grain_in = grain_pass_input(g, l);
  const GrainPassState grain_state = grain_pass_state(g, l);
  const PairForceInput pair_in = pair_force_input(g, l);
  const PairForceOutput pair_out = pair_force_output(l);
  const SegmentSums sums = segment_sums(l);
  PassScratch scratch;
  scratch.ensure_rings(threads, pair_ring_size(l.row_start.data(), n),
                       kFarRecord<true> * segment_term_records(sums.far_start, units));
  SplitTimes out;
  out.grain_unit.assign(units, 1e300);
  out.pair_unit.assign(units, 1e300);
  std::vector<double> grain_wall, pair_wall, start[2][2], tail[2][2];
  std::vector<std::int64_t> unit_ns(units);
  std::int64_t begun[2], ended[2];
  auto share = [&](int t) {
    if (threads == 1) return std::make_pair(std::size_t{0}, units);
    return t == 0 ? std::make_pair(std::size_t{0}, cut) : std::make_pair(cut, units);
  };
  auto pass = [&](int which, std::vector<double>& best, auto&& unit) {
    const std::int64_t launch = now_ns();
    ThreadTeam::shared().run(threads, [&](int t) {
      begun[t] = now_ns();
      const auto [lo, hi] = share(t);
      for (std::size_t u = lo; u < hi; ++u) {
        const std::int64_t a = now_ns();
        unit(t, u);
        unit_ns[u] = now_ns() - a;
      }
      ended[t] = now_ns();
    });
    const std::int64_t back = now_ns();
    for (std::size_t u = 0; u < units; ++u)
      best[u] = std::min(best[u], static_cast<double>(unit_ns[u]));
    for (int t = 0; t < threads; ++t) {
      start[which][t].push_back(static_cast<double>(begun[t] - launch));
      tail[which][t].push_back(static_cast<double>(back - ended[t]));
    }
    return static_cast<double>(back - launch);
  };
  // The passes on the threads of one hold, as the run driver's steps run them.
  ThreadTeam::shared().hold(threads, [&] {
    for (int k = 0; k < steps; ++k) {
      const double gw = pass(0, out.grain_unit, [&](int, std::size_t u) {
        integrate_grains<true, false>(control, grain_in, grain_state, u * kForceSegment,
                                      std::min(n, (u + 1) * kForceSegment));
      });
      const double pw = pass(1, out.pair_unit, [&](int t, std::size_t u) {
        compute_segment_forces<FrictionalLaw, double, false>(
            sim.box, sim.parameters().law, sim.parameters().dt, pair_in, pair_out,
            l.row_start.data(), n, u, u + 1, sums, scratch.ring(t));
      });
      if (k < 5) continue;  // first steps: the data move to their thread
      grain_wall.push_back(gw);
      pair_wall.push_back(pw);
    }
  });
  out.grain_wall = median(grain_wall);
  out.pair_wall = median(pair_wall);
  for (int p = 0; p < 2; ++p)
    for (int t = 0; t < threads; ++t) {
      out.start[p][t] = median(start[p][t]);
      out.tail[p][t] = median(tail[p][t]);
    }
  return out;
}

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 14641;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 80;
  const bool per_unit = argc > 3 && std::strcmp(argv[3], "--units") == 0;
  if (n < 2 * static_cast<long>(kForceSegment) || steps < 10) {
    std::fprintf(stderr, "pass_split: N must be at least %zu and steps at least 10\n",
                 2 * kForceSegment);
    return 2;
  }
  omp_set_num_threads(2);
  Simulation base = build_packing(n, true, 1);
  base.sync_velocity_estimates();
  base.recompute_forces();
  const NeighborList& l = base.list;
  const std::size_t units = force_segment_count(static_cast<std::size_t>(n));
  const std::size_t cut =
      segment_share(l.row_start.data(), static_cast<std::size_t>(n), 1, 2).first;
  // Pairs joining the two sides, by the unit of i (pair pass) and of j (grain pass).
  std::vector<int> cross_i(units, 0), cross_j(units, 0);
  int cross = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i)
    for (std::int64_t p = l.row_start[i]; p < l.row_start[i + 1]; ++p) {
      const auto j = static_cast<std::size_t>(l.pair_j[p]);
      if ((i / kForceSegment < cut) != (j / kForceSegment < cut)) {
        ++cross_i[i / kForceSegment];
        ++cross_j[j / kForceSegment];
        ++cross;
      }
    }
  std::printf("N = %ld, %zu units of %zu grains, cut at unit %zu; %zu pairs, %d join the sides\n",
              n, units, kForceSegment, cut, l.pairs(), cross);
  std::printf("times in us\n");
  const SplitTimes one = run_split(base, 1, cut, steps);
  const SplitTimes two = run_split(base, 2, cut, steps);
  auto sum = [&](const std::vector<double>& v, std::size_t lo, std::size_t hi) {
    double s = 0;
    for (std::size_t u = lo; u < hi; ++u) s += v[u];
    return s / 1e3;
  };
  std::printf("%-32s %12s %12s\n", "", "1 thread", "2 threads");
  auto print_pass = [&](const char* name, double SplitTimes::*wall,
                        std::vector<double> SplitTimes::*unit) {
    std::printf("%-32s %12.1f %12.1f\n", name, one.*wall / 1e3, two.*wall / 1e3);
    std::printf("%-32s %12.1f %12.1f\n", "  units of side 0 (best each)", sum(one.*unit, 0, cut),
                sum(two.*unit, 0, cut));
    std::printf("%-32s %12.1f %12.1f\n", "  units of side 1 (best each)",
                sum(one.*unit, cut, units), sum(two.*unit, cut, units));
  };
  print_pass("grain pass, wall (median)", &SplitTimes::grain_wall, &SplitTimes::grain_unit);
  print_pass("pair pass, wall (median)", &SplitTimes::pair_wall, &SplitTimes::pair_unit);
  std::printf(
      "two threads: thread 1 starts %.2f / %.2f after the launch (grain / pair pass);\n"
      "the launch returns %.2f / %.2f after thread 0 ends, %.2f / %.2f after thread 1\n",
      two.start[0][1] / 1e3, two.start[1][1] / 1e3, two.tail[0][0] / 1e3, two.tail[1][0] / 1e3,
      two.tail[0][1] / 1e3, two.tail[1][1] / 1e3);
  if (per_unit) {
    std::printf("%5s %5s %9s %9s %9s %9s %9s %9s\n", "unit", "side", "grain 1t", "grain 2t",
                "cross j", "pair 1t", "pair 2t", "cross i");
    for (std::size_t u = 0; u < units; ++u)
      std::printf("%5zu %5d %9.2f %9.2f %9d %9.2f %9.2f %9d\n", u, u < cut ? 0 : 1,
                  one.grain_unit[u] / 1e3, two.grain_unit[u] / 1e3, cross_j[u],
                  one.pair_unit[u] / 1e3, two.pair_unit[u] / 1e3, cross_i[u]);
  }
  return 0;
}

}  // namespace
}  // namespace shearcell::bench

int main(int argc, char** argv) {
  return shearcell::bench::main(argc, argv);
}
