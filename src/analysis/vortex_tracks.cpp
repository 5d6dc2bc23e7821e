#include "src/analysis/vortex_tracks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "src/core/block_error.h"

namespace shearcell {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMotionFields = 5;

void check_sets(const VortexSets& sets, std::size_t grains) {
  for (std::size_t v = 0; v < sets.count(); ++v) {
    if (sets.offsets[v] < 0 || sets.offsets[v + 1] < sets.offsets[v] ||
        static_cast<std::size_t>(sets.offsets[v + 1]) > sets.grains.size()) {
      throw std::invalid_argument("vortex tracks: vortex offsets are not a compressed-row index");
    }
    for (const std::int32_t g : sets.vortex(v)) {
      if (g < 0 || static_cast<std::size_t>(g) >= grains)
        throw std::invalid_argument("vortex tracks: vortex grain out of range");
    }
  }
}

}  // namespace

VortexTracker::VortexTracker(std::size_t grains, const VortexTrackOptions& options)
    : options_(options), grains_(grains), blocks_(options.blocks) {
  if (!(options.interval > 0.0) || !(options.overlap > 0.0 && options.overlap <= 1.0) ||
      options.blocks < 1 || options.expected_frames < 1) {
    throw std::invalid_argument(
        "vortex tracks: interval, blocks and expected_frames must be > 0, overlap in (0, 1]");
  }
  member_track_.assign(grains, -1);
  member_first_frame_.assign(grains, 0);
  member_first_y_.assign(grains, 0.0);
  member_last_y_.assign(grains, 0.0);
}

std::int64_t VortexTracker::block_of(std::int64_t frame) const {
  return std::min(blocks_ - 1, frame * options_.blocks / options_.expected_frames);
}

FrameMatch VortexTracker::match(const VortexSets& previous, const VortexSets& current,
                                std::size_t grains, double overlap) {
  check_sets(previous, grains);
  check_sets(current, grains);
  const std::size_t np = previous.count(), nc = current.count();
  // The previous frame's memberships by grain (compressed rows, vortices ascending).
  std::vector<std::int32_t> start(grains + 1, 0);
  for (std::size_t p = 0; p < np; ++p)
    for (const std::int32_t g : previous.vortex(p)) ++start[g + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::int32_t> cursor(start.begin(), start.end() - 1), member(start[grains]);
  for (std::size_t p = 0; p < np; ++p)
    for (const std::int32_t g : previous.vortex(p))
      member[cursor[g]++] = static_cast<std::int32_t>(p);

  FrameMatch m;
  m.predecessor.assign(nc, -1);
  std::vector<std::int64_t> predecessor_shared(nc, 0);
  std::vector<std::int32_t> successor(np, -1);
  std::vector<std::int64_t> successor_shared(np, 0);
  std::vector<std::int64_t> shared(np, 0);
  std::vector<std::int32_t> touched;
  for (std::size_t c = 0; c < nc; ++c) {
    touched.clear();
    for (const std::int32_t g : current.vortex(c)) {
      for (std::int32_t k = start[g]; k < start[g + 1]; ++k) {
        if (shared[member[k]]++ == 0) touched.push_back(member[k]);
      }
    }
    std::sort(touched.begin(), touched.end());  // ties go to the lowest index
    const auto size_c = static_cast<double>(current.vortex(c).size());
    std::int64_t best = 0;
    std::int32_t best_p = -1;
    for (const std::int32_t p : touched) {
      const std::int64_t s = shared[p];
      if (s > best) {
        best = s;
        best_p = p;
      }
      // c ascends, so a strictly larger share is needed to replace an earlier c.
      const auto size_p = static_cast<double>(previous.vortex(p).size());
      if (static_cast<double>(s) >= overlap * size_p && s > successor_shared[p]) {
        successor_shared[p] = s;
        successor[p] = static_cast<std::int32_t>(c);
      }
      shared[p] = 0;
    }
    if (best_p >= 0 && static_cast<double>(best) >= overlap * size_c) {
      m.predecessor[c] = best_p;
      predecessor_shared[c] = best;
    }
  }
  // Of the claimants of one p, the one sharing most (ties: the lowest c) continues it.
  std::vector<std::int32_t> heir(np, -1);
  std::vector<std::int64_t> claimants(np, 0);
  for (std::size_t c = 0; c < nc; ++c) {
    const std::int32_t p = m.predecessor[c];
    if (p < 0) continue;
    ++claimants[p];
    if (heir[p] < 0 || predecessor_shared[c] > predecessor_shared[heir[p]])
      heir[p] = static_cast<std::int32_t>(c);
  }
  std::vector<std::int64_t> incoming(nc, 0);
  for (std::size_t p = 0; p < np; ++p) {
    if (claimants[p] > 1) m.splits += claimants[p] - 1;
    if (heir[p] < 0) ++m.deaths;
    if (successor[p] >= 0) ++incoming[successor[p]];
  }
  for (std::size_t c = 0; c < nc; ++c) {
    if (incoming[c] > 1) m.merges += incoming[c] - 1;
    const std::int32_t p = m.predecessor[c];
    if (p >= 0 && heir[p] != static_cast<std::int32_t>(c)) m.predecessor[c] = -1;
    if (m.predecessor[c] < 0) ++m.births;
  }
  return m;
}

VortexMotion VortexTracker::rigid_motion(std::span<const std::int32_t> members,
                                         std::span<const double> x, std::span<const double> y,
                                         std::span<const double> vx, std::span<const double> vy,
                                         const LeesEdwardsBox& box) {
  VortexMotion m;
  if (members.empty()) return m;
  const std::int32_t a = members[0];
  const auto n = static_cast<double>(members.size());
  // Positions and velocities in the frame of the first grain's image.
  double sx = 0, sy = 0, svx = 0, svy = 0;
  for (const std::int32_t j : members) {
    const PairSeparation s = separation(box, x[a], y[a], x[j], y[j]);
    sx += s.dx;
    sy += s.dy;
    svx += vx[j] - s.image * box.image_velocity();
    svy += vy[j];
  }
  const double cx = sx / n, cy = sy / n, cvx = svx / n, cvy = svy / n;
  double torque = 0, inertia = 0;
  for (const std::int32_t j : members) {
    const PairSeparation s = separation(box, x[a], y[a], x[j], y[j]);
    const double rx = s.dx - cx, ry = s.dy - cy;
    const double ux = vx[j] - s.image * box.image_velocity() - cvx, uy = vy[j] - cvy;
    torque += rx * uy - ry * ux;
    inertia += rx * rx + ry * ry;
  }
  m.rotation_rate = inertia > 0 ? torque / inertia : 0.0;
  const double centre_y = y[a] + cy;  // may lie outside [0, H): the mean flow continues there
  m.drift_vx = cvx - streaming_velocity(box, centre_y);
  m.drift_vy = cvy;
  double wx = x[a] + cx, wy = centre_y, wvx = cvx;
  wrap_into_cell(box, wx, wy, wvx);
  m.centre_x = wx;
  m.centre_y = wy;
  return m;
}

void VortexTracker::add_frame(std::span<const double> x, std::span<const double> y,
                              std::span<const double> vx, std::span<const double> vy,
                              std::span<const double> displacement_y, const LeesEdwardsBox& box,
                              const VortexSets& vortices,
                              std::span<const std::int32_t> grain_label) {
  if (x.size() != grains_ || y.size() != grains_ || vx.size() != grains_ || vy.size() != grains_ ||
      displacement_y.size() != grains_ || grain_label.size() != grains_) {
    throw std::invalid_argument("vortex tracks: arrays differ from the grain count");
  }
  const std::size_t nc = vortices.count();
  std::vector<std::int64_t> track(nc, -1);
  if (frames_ > 0) {
    const VortexSets previous{previous_offsets_, previous_grains_};
    const FrameMatch m = match(previous, vortices, grains_, options_.overlap);
    births_ += m.births;
    deaths_ += m.deaths;
    merges_ += m.merges;
    splits_ += m.splits;
    for (std::size_t c = 0; c < nc; ++c)
      if (m.predecessor[c] >= 0) track[c] = previous_track_[m.predecessor[c]];
  } else {
    check_sets(vortices, grains_);
  }
  for (std::size_t c = 0; c < nc; ++c) {
    if (track[c] < 0) {
      track[c] = static_cast<std::int64_t>(track_first_.size());
      track_first_.push_back(frames_);
      track_last_.push_back(frames_);
    }
    track_last_[track[c]] = frames_;
    const std::span<const std::int32_t> members = vortices.vortex(c);
    const VortexMotion motion = rigid_motion(members, x, y, vx, vy, box);
    observation_track_.push_back(track[c]);
    observation_frame_.push_back(frames_);
    observation_size_.push_back(static_cast<std::int64_t>(members.size()));
    observation_motion_.insert(
        observation_motion_.end(),
        {motion.centre_x, motion.centre_y, motion.drift_vx, motion.drift_vy, motion.rotation_rate});
  }
  // Stays: a grain's track this frame against the one it was in.
  for (std::size_t g = 0; g < grains_; ++g) {
    const std::int32_t label = grain_label[g];
    if (label >= static_cast<std::int32_t>(nc))
      throw std::invalid_argument("vortex tracks: grain label beyond the vortex count");
    const std::int64_t now = label >= 0 ? track[label] : -1;
    if (now == member_track_[g]) {
      if (now >= 0) member_last_y_[g] = displacement_y[g];
      continue;
    }
    if (member_track_[g] >= 0 && member_first_frame_[g] > 0) {
      step_.push_back(member_last_y_[g] - member_first_y_[g]);
      step_end_frame_.push_back(frames_ - 1);
    }
    member_track_[g] = now;
    member_first_frame_[g] = frames_;
    member_first_y_[g] = displacement_y[g];
    member_last_y_[g] = displacement_y[g];
  }
  previous_offsets_.assign(vortices.offsets.begin(), vortices.offsets.end());
  previous_grains_.assign(vortices.grains.begin(), vortices.grains.end());
  previous_track_ = track;
  ++frames_;
}

double VortexTracker::restricted_mean_lifetime(std::span<const double> lifetime,
                                               std::span<const std::uint8_t> censored) {
  const std::size_t n = std::min(lifetime.size(), censored.size());
  if (n == 0) return kNaN;
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  // By time; at equal times deaths (censored = 0) first.
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (lifetime[a] != lifetime[b]) return lifetime[a] < lifetime[b];
    return censored[a] < censored[b];
  });
  double survival = 1.0, mean = 0.0, previous_time = 0.0;
  std::size_t k = 0;
  while (k < n) {
    const double t = lifetime[order[k]];
    mean += survival * (t - previous_time);
    previous_time = t;
    const auto at_risk = static_cast<double>(n - k);
    std::size_t deaths = 0;
    while (k < n && lifetime[order[k]] == t) {
      deaths += censored[order[k]] ? 0 : 1;
      ++k;
    }
    survival *= 1.0 - static_cast<double>(deaths) / at_risk;
  }
  return mean;
}

VortexTrackResult VortexTracker::result() const {
  VortexTrackResult r;
  r.frames = frames_;
  r.tracks = static_cast<std::int64_t>(track_first_.size());
  r.births = births_;
  r.deaths = deaths_;
  r.merges = merges_;
  r.splits = splits_;
  r.strain_covered = frames_ > 1 ? static_cast<double>(frames_ - 1) * options_.interval : 0.0;

  // Lifetimes of the tracks born in the window.
  std::vector<double> lifetime;
  std::vector<std::uint8_t> censored;
  std::vector<std::int64_t> block;
  double completed_sum = 0, completed_squares = 0;
  std::int64_t completed = 0;
  for (std::size_t t = 0; t < track_first_.size(); ++t) {
    if (track_first_[t] == 0) continue;
    const double life =
        static_cast<double>(track_last_[t] - track_first_[t] + 1) * options_.interval;
    const bool alive = track_last_[t] == frames_ - 1;
    lifetime.push_back(life);
    censored.push_back(alive ? 1 : 0);
    block.push_back(block_of(track_first_[t]));
    if (!alive) {
      completed_sum += life;
      completed_squares += life * life;
      ++completed;
    } else {
      ++r.censored_tracks;
    }
  }
  r.lifetime_tracks = static_cast<std::int64_t>(lifetime.size());
  r.censored_fraction = lifetime.empty() ? kNaN
                                         : static_cast<double>(r.censored_tracks) /
                                               static_cast<double>(lifetime.size());
  r.lifetime = restricted_mean_lifetime(lifetime, censored);
  r.completed_lifetime = completed > 0 ? completed_sum / static_cast<double>(completed) : kNaN;
  r.completed_lifetime_err = kNaN;
  if (completed > 1) {
    const auto c = static_cast<double>(completed);
    const double variance = (completed_squares - completed_sum * completed_sum / c) / (c - 1);
    r.completed_lifetime_err = std::sqrt(std::max(0.0, variance) / c);
  }
  // Jackknife over birth blocks: the estimate without each non-empty block.
  std::vector<double> leave_out;
  for (std::int64_t b = 0; b < blocks_; ++b) {
    std::vector<double> l;
    std::vector<std::uint8_t> c;
    bool present = false;
    for (std::size_t k = 0; k < lifetime.size(); ++k) {
      if (block[k] == b) {
        present = true;
        continue;
      }
      l.push_back(lifetime[k]);
      c.push_back(censored[k]);
    }
    if (present && !l.empty()) leave_out.push_back(restricted_mean_lifetime(l, c));
  }
  r.lifetime_err = kNaN;
  if (leave_out.size() >= 2) {
    const BlockSpread s = block_spread(leave_out);
    const auto m = static_cast<double>(leave_out.size());
    r.lifetime_err = std::sqrt((m - 1.0) / m * s.squares);
  }

  // Rotation and drift: means over observations, errors over frame blocks.
  const auto blocks = static_cast<std::size_t>(blocks_);
  std::vector<double> rotation_sum(blocks, 0), drift_sum(blocks, 0), count(blocks, 0);
  double rotation_total = 0, drift_total = 0;
  for (std::size_t k = 0; k < observation_track_.size(); ++k) {
    const double* motion = observation_motion_.data() + k * kMotionFields;
    const double omega = motion[4];
    const double drift = std::hypot(motion[2], motion[3]);
    const auto b = static_cast<std::size_t>(block_of(observation_frame_[k]));
    rotation_sum[b] += omega;
    drift_sum[b] += drift;
    count[b] += 1;
    rotation_total += omega;
    drift_total += drift;
  }
  const auto observations = static_cast<double>(observation_track_.size());
  r.rotation_rate = observations > 0 ? rotation_total / observations : kNaN;
  r.drift_speed = observations > 0 ? drift_total / observations : kNaN;
  std::vector<double> rotation_block(blocks, kNaN), drift_block(blocks, kNaN);
  for (std::size_t b = 0; b < blocks; ++b) {
    if (count[b] == 0) continue;
    rotation_block[b] = rotation_sum[b] / count[b];
    drift_block[b] = drift_sum[b] / count[b];
  }
  r.rotation_rate_err = finite_block_spread(rotation_block).standard_error();
  r.drift_speed_err = finite_block_spread(drift_block).standard_error();

  // Steps: s = RMS of completed stays, error over end-frame blocks.
  std::vector<double> square_sum(blocks, 0), stays(blocks, 0);
  double squares = 0;
  for (std::size_t k = 0; k < step_.size(); ++k) {
    const auto b = static_cast<std::size_t>(block_of(step_end_frame_[k]));
    square_sum[b] += step_[k] * step_[k];
    stays[b] += 1;
    squares += step_[k] * step_[k];
  }
  r.steps = static_cast<std::int64_t>(step_.size());
  r.step_rms = step_.empty() ? kNaN : std::sqrt(squares / static_cast<double>(step_.size()));
  std::vector<double> step_block(blocks, kNaN);
  for (std::size_t b = 0; b < blocks; ++b)
    if (stays[b] > 0) step_block[b] = std::sqrt(square_sum[b] / stays[b]);
  r.step_rms_err = finite_block_spread(step_block).standard_error();
  return r;
}

std::vector<double> VortexTracker::observations() const {
  std::vector<double> out;
  out.reserve(observation_track_.size() * kObservationColumns);
  for (std::size_t k = 0; k < observation_track_.size(); ++k) {
    const double* motion = observation_motion_.data() + k * kMotionFields;
    out.insert(out.end(), {static_cast<double>(observation_track_[k]),
                           static_cast<double>(observation_frame_[k]),
                           static_cast<double>(observation_size_[k]), motion[0], motion[1],
                           motion[2], motion[3], motion[4]});
  }
  return out;
}

std::vector<std::int64_t> VortexTracker::track_table() const {
  std::vector<std::int64_t> out;
  for (std::size_t t = 0; t < track_first_.size(); ++t) {
    out.insert(out.end(), {track_first_[t], track_last_[t], track_first_[t] == 0 ? 1 : 0,
                           track_last_[t] == frames_ - 1 ? 1 : 0});
  }
  return out;
}

std::vector<std::int64_t> VortexTracker::checkpoint_layout() const {
  std::vector<std::int64_t> layout = {static_cast<std::int64_t>(grains_), options_.blocks,
                                      options_.expected_frames};
  if (blocks_ != options_.blocks) layout.push_back(blocks_);
  return layout;
}

void VortexTracker::check_checkpoint_layout(const std::vector<std::int64_t>& layout,
                                            const std::vector<double>& options) const {
  if (layout != checkpoint_layout() ||
      options != std::vector<double>{options_.interval, options_.overlap}) {
    throw std::invalid_argument(
        "vortex tracks checkpoint: grains or options differ from this run's");
  }
}

void VortexTracker::restore_checkpoint_counters(const std::vector<std::int64_t>& counters) {
  if (counters.size() != 5) throw std::invalid_argument("vortex tracks checkpoint: counters");
  const std::size_t observations = observation_track_.size();
  if (member_track_.size() != grains_ || member_first_frame_.size() != grains_ ||
      member_first_y_.size() != grains_ || member_last_y_.size() != grains_ ||
      track_first_.size() != track_last_.size() || step_.size() != step_end_frame_.size() ||
      observation_frame_.size() != observations || observation_size_.size() != observations ||
      observation_motion_.size() != observations * kMotionFields ||
      previous_track_.size() + (previous_offsets_.empty() ? 0 : 1) != previous_offsets_.size()) {
    throw std::invalid_argument("vortex tracks checkpoint: array sizes inconsistent");
  }
  frames_ = counters[0];
  births_ = counters[1];
  deaths_ = counters[2];
  merges_ = counters[3];
  splits_ = counters[4];
}

}  // namespace shearcell
