// What this machine's memory gives a pass that streams many arrays at once: the read bandwidth of
// K arrays read in lockstep (32 doubles of each in turn, as a pass over grains reads its fields),
// for a working set that fits in L2 (2 MB is the L2 of both cores) and one that does not (16 MB,
// the engine's per-step data at N = 58,000). The arrays are the engine's own (AlignedVector: 2 MB
// pages, staggered starts), so the figure is the one its passes meet. docs/performance.md quotes
// it: past about 12 streams the hardware prefetchers lose track and the bandwidth from L3 drops.
//
//   bench_memory --benchmark_filter=StreamRead
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "src/core/aligned_vector.h"

namespace shearcell::bench {
namespace {

// Args: {streams, working set in MB}.
void BM_StreamRead(benchmark::State& state) {
  const auto streams = static_cast<std::size_t>(state.range(0));
  const std::size_t bytes = static_cast<std::size_t>(state.range(1)) << 20;
  const std::size_t length = bytes / sizeof(double) / streams / 32 * 32;
  std::vector<AlignedVector<double>> arrays;
  for (std::size_t k = 0; k < streams; ++k) {
    arrays.emplace_back(length);
    for (std::size_t i = 0; i < length; ++i) arrays[k][i] = static_cast<double>(i + k);
  }
  std::vector<const double*> base(streams);
  for (std::size_t k = 0; k < streams; ++k) base[k] = arrays[k].data();
  for (auto _ : state) {
    // Four sums, so the adds do not form one dependency chain.
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    for (std::size_t i = 0; i < length; i += 32)
      for (std::size_t k = 0; k < streams; ++k) {
        const double* p = base[k] + i;
        for (std::size_t j = 0; j < 32; j += 4) {
          s0 += p[j];
          s1 += p[j + 1];
          s2 += p[j + 2];
          s3 += p[j + 3];
        }
      }
    double sum = s0 + s1 + s2 + s3;
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(streams * length * sizeof(double)));
}

BENCHMARK(BM_StreamRead)
    ->Name("StreamRead")
    ->ArgsProduct({{2, 4, 8, 12, 16, 24, 32}, {2, 16}})
    ->ArgNames({"streams", "MB"});

}  // namespace
}  // namespace shearcell::bench

BENCHMARK_MAIN();
