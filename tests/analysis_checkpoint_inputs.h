#pragma once
// Deterministic inputs for the analysis checkpoint tests, and the text form of a checkpoint's
// arrays. tests/golden/analysis_checkpoint.txt holds the arrays the accumulators wrote for the
// first kCheckpointSamples MSD samples and kCheckpointFrames vortex frames of these inputs; the
// tests check that the accumulators write the same arrays and resume from them.
//
// Every input is a small multiple of 2^-10 (positions, velocities) or 2^-13 (MSD displacements),
// so the MSD sums are exact in double arithmetic. The tracker's motions (centres, drifts,
// rotation rates) are rounded results: freshly computed, they match the golden record's bits on
// hosts that evaluate them as the one that wrote it (x86-64, -march=native, GCC).
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernels/lees_edwards.h"
#include "src/analysis/delaunay.h"
#include "src/analysis/msd.h"
#include "src/analysis/pair_correlation.h"
#include "src/analysis/vortex_tracks.h"

namespace shearcell::checkpoint_inputs {

/// splitmix64's finaliser of (a, b, c), mapped to a multiple of 2^-10 in [-1/2, 1/2).
inline double centred_unit(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  std::uint64_t z = a * 0x9E3779B97F4A7C15ULL + b * 0xBF58476D1CE4E5B9ULL + c + 1;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 54) / 1024.0 - 0.5;
}

// MSD: 16 grains sampled every 0.5 t_i over a window of 10 t_i (M = 20), at most 8 origins.
constexpr std::size_t kMsdGrains = 16;
constexpr std::int64_t kMsdSamples = 30;  ///< past the window's 21 samples
constexpr std::int64_t kCheckpointSamples = 14;
inline MsdOptions msd_options() {
  return MsdOptions{.sample_interval = 0.5,
                    .window_length = 10.0,
                    .shear_rate = 1.0,
                    .fit_from = 2.0,
                    .max_origins = 8,
                    .lags_per_decade = 10,
                    .blocks = 2};
}
inline double msd_time(std::int64_t sample) {
  return 0.5 * static_cast<double>(sample);
}
/// Grain i's accumulated y displacement at `sample`: a walk of steps in [-1/16, 1/16).
inline std::vector<double> msd_sample(std::int64_t sample) {
  std::vector<double> dy(kMsdGrains, 0.0);
  for (std::size_t i = 0; i < kMsdGrains; ++i)
    for (std::int64_t k = 0; k < sample; ++k)
      dy[i] += centred_unit(1, i, static_cast<std::uint64_t>(k)) / 8.0;
  return dy;
}

// Vortex frames: an 8 x 8 lattice of spacing 1, shaken by up to 0.3, in an 8 x 8 cell sheared at
// 0.5 / t_i; each grain's velocity is the mean flow plus a noise that is mostly the grain's own
// from frame to frame (so that vortices persist and the tracker links them).
constexpr std::size_t kSide = 8;
constexpr std::size_t kVortexGrains = kSide * kSide;
constexpr std::int64_t kFrames = 6;
constexpr std::int64_t kCheckpointFrames = 3;

struct Frame {
  LeesEdwardsBox box;
  std::vector<double> x, y, vx, vy, dy;
};

inline Frame frame(std::int64_t index) {
  const auto f = static_cast<std::uint64_t>(index);
  Frame s;
  s.box = LeesEdwardsBox{static_cast<double>(kSide), static_cast<double>(kSide),
                         0.125 * static_cast<double>(index), 0.5};
  for (std::size_t g = 0; g < kVortexGrains; ++g) {
    const double x = 0.5 + static_cast<double>(g % kSide) + 0.5 * centred_unit(2, g, 0) +
                     0.0625 * centred_unit(3, g, f);
    const double y = 0.5 + static_cast<double>(g / kSide) + 0.5 * centred_unit(4, g, 0) +
                     0.0625 * centred_unit(5, g, f);
    s.x.push_back(x);
    s.y.push_back(y);
    s.vx.push_back(0.5 * (y - 4.0) + 0.75 * centred_unit(6, g, 0) + 0.25 * centred_unit(7, g, f));
    s.vy.push_back(0.75 * centred_unit(8, g, 0) + 0.25 * centred_unit(9, g, f));
    s.dy.push_back(0.125 * static_cast<double>(index) * centred_unit(10, g, 0));
  }
  return s;
}

inline PairCorrelationOptions pair_options() {
  PairCorrelationOptions o;
  o.r_max = 4.0;
  o.bin_width = 0.25;
  o.self_pairs = true;
  o.expected_snapshots = kFrames;
  o.blocks = 3;
  o.reference_every = 2;
  o.exact_within = 1.5;
  return o;
}

inline VortexTrackOptions track_options() {
  VortexTrackOptions o;
  o.interval = 0.125;
  o.overlap = 0.5;
  o.expected_frames = kFrames;
  o.blocks = 3;
  return o;
}

/// The accumulators of the online analyses, fed with the inputs above as the engine feeds them.
struct Accumulators {
  MsdAccumulator msd{kMsdGrains, msd_options()};
  VortexStatistics statistics;
  PairCorrelationAccumulator pair_correlation{pair_options()};
  VortexTracker tracker{kVortexGrains, track_options()};
  std::int64_t msd_samples = 0, frames = 0;

  void add_msd_samples(std::int64_t until) {
    for (; msd_samples < until; ++msd_samples)
      msd.add_sample(msd_time(msd_samples), msd_sample(msd_samples));
  }
  void add_frames(std::int64_t until) {
    for (; frames < until; ++frames) {
      const Frame f = frame(frames);
      const PeriodicTriangulation& t = delaunay_.triangulate(f.x, f.y, f.box);
      detector_.detect(f.x, f.y, f.vx, f.vy, f.box, t);
      statistics.add(detector_);
      pair_correlation.add_snapshot(f.x, f.y, f.box, detector_.vortex_sets());
      tracker.add_frame(f.x, f.y, f.vx, f.vy, f.dy, f.box, detector_.vortex_sets(),
                        detector_.grain_label());
    }
  }

 private:
  PeriodicDelaunay delaunay_;
  VortexDetector detector_;
};

/// A checkpoint's arrays: reals as the hexadecimal bits of each double (exact, NaN included).
struct Arrays {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<std::int64_t>> integers;
  bool operator==(const Arrays&) const = default;
};

/// One array a line: `real <key> <count> <bits as 16 hex digits>...` or
/// `integer <key> <count> <decimal>...`; lines starting with '#' are comments.
inline std::string arrays_text(const Arrays& arrays) {
  std::ostringstream out;
  for (const auto& [key, values] : arrays.reals) {
    out << "real " << key << ' ' << values.size();
    for (const double v : values) {
      std::uint64_t bits = 0;
      static_assert(sizeof bits == sizeof v);
      std::memcpy(&bits, &v, sizeof v);
      char hex[17];
      std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(bits));
      out << ' ' << hex;
    }
    out << '\n';
  }
  for (const auto& [key, values] : arrays.integers) {
    out << "integer " << key << ' ' << values.size();
    for (const std::int64_t v : values) out << ' ' << v;
    out << '\n';
  }
  return out.str();
}

inline Arrays read_arrays(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  Arrays arrays;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string kind, key;
    std::size_t count = 0;
    if (!(fields >> kind >> key >> count)) throw std::runtime_error(path + ": bad line " + line);
    if (kind == "real") {
      auto& values = arrays.reals[key];
      for (std::size_t k = 0; k < count; ++k) {
        std::string hex;
        if (!(fields >> hex)) throw std::runtime_error(path + ": short array " + key);
        const std::uint64_t bits = std::stoull(hex, nullptr, 16);
        double v = 0;
        std::memcpy(&v, &bits, sizeof v);
        values.push_back(v);
      }
    } else if (kind == "integer") {
      auto& values = arrays.integers[key];
      for (std::size_t k = 0; k < count; ++k) {
        std::int64_t v = 0;
        if (!(fields >> v)) throw std::runtime_error(path + ": short array " + key);
        values.push_back(v);
      }
    } else {
      throw std::runtime_error(path + ": unknown kind " + kind);
    }
  }
  return arrays;
}

}  // namespace shearcell::checkpoint_inputs
