// What this machine's memory gives a pass that streams many arrays at once: the read bandwidth of
// K arrays read in lockstep (32 doubles of each in turn, as a pass over grains reads its fields),
// for a working set in L2 (512 kB of the 1 MB), one past it (4 MB, about a step's data at
// N = 14,641), a large one (16 MB, about N = 58,000) and one out of any cache (64 MB, about
// N = 250,000). The arrays are the engine's own (AlignedVector: 2 MB pages, staggered starts), so
// the figure is the one its passes meet.
// docs/performance.md quotes it: from L3 the bandwidth falls as the arrays multiply.
//
//   bench_memory --benchmark_filter=StreamRead
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "src/core/aligned_vector.h"

namespace shearcell::bench {
namespace {

// Args: {streams, working set in kB}.
void BM_StreamRead(benchmark::State& state) {
  const auto streams = static_cast<std::size_t>(state.range(0));
  const std::size_t bytes = static_cast<std::size_t>(state.range(1)) << 10;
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
    ->ArgsProduct({{2, 4, 8, 12, 16, 24, 32}, {512, 4096, 16384, 65536}})
    ->ArgNames({"streams", "kB"});

}  // namespace
}  // namespace shearcell::bench

BENCHMARK_MAIN();
