#include "src/engine/neighbor_list.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "kernels/range_split.h"
#include "kernels/segment_sums.h"
#include "src/core/errors.h"
#include "src/engine/thread_team.h"

namespace shearcell {

bool NeighborList::needs_rebuild(double max_skin_displacement_sq) const {
  const double u_max = std::sqrt(max_skin_displacement_sq);
  const double servo = servo_log_since_build;
  const double transverse_reach = (max_diameter_ + 2.0 * u_max) * (1.0 + servo);
  const double change = 2.0 * u_max + (strain_since_build + servo) * transverse_reach;
  return change >= skin_;
}

void NeighborList::bin_rows(const Grains& grains) {
  const std::size_t n = grains.size();
  const std::int32_t cells = grid_.count();
  cell_of_.resize(n);
  for (std::size_t g = 0; g < n; ++g)
    cell_of_[g] = grid_.row(grains.y[g]) * grid_.nx + grid_.column(grains.x[g]);
  cell_start_.assign(cells + 1, 0);
  for (std::size_t g = 0; g < n; ++g) ++cell_start_[cell_of_[g] + 1];
  for (std::int32_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_members_.resize(n);
  binned_x_.resize(n);
  binned_y_.resize(n);
  binned_radius_.resize(n);
  order_.assign(cell_start_.begin(), cell_start_.end() - 1);  // fill cursors
  for (std::size_t g = 0; g < n; ++g) {
    const std::int32_t k = order_[cell_of_[g]]++;
    cell_members_[k] = static_cast<std::int32_t>(g);
    binned_x_[k] = grains.x[g];
    binned_y_[k] = grains.y[g];
    binned_radius_[k] = grains.radius[g];
  }
}

void NeighborList::sort_along_curve(Grains& grains) {
  const std::size_t n = grains.size();
  const std::int32_t cells = grid_.count();
  if (grid_.nx != ranked_nx_ || grid_.ny != ranked_ny_) {
    // Number the cells along the Hilbert curve; the ranks depend on the grid's shape only.
    std::uint32_t order = 1;
    while (order < static_cast<std::uint32_t>(std::max(grid_.nx, grid_.ny))) order *= 2;
    std::vector<std::pair<std::uint64_t, std::int32_t>> keys(cells);
    for (std::int32_t r = 0; r < grid_.ny; ++r)
      for (std::int32_t c = 0; c < grid_.nx; ++c)
        keys[r * grid_.nx + c] = {hilbert_index(c, r, order), r * grid_.nx + c};
    std::sort(keys.begin(), keys.end());
    cell_rank_.resize(cells);
    for (std::int32_t k = 0; k < cells; ++k) cell_rank_[keys[k].second] = k;
    ranked_nx_ = grid_.nx;
    ranked_ny_ = grid_.ny;
  }
  // A counting sort by curve position, stable in the current slots: slot k of the sorted order
  // holds the grain now in slot old_slot_[k].
  rank_start_.assign(cells + 1, 0);
  for (std::size_t g = 0; g < n; ++g) ++rank_start_[cell_rank_[cell_of_[g]] + 1];
  for (std::int32_t c = 0; c < cells; ++c) rank_start_[c + 1] += rank_start_[c];
  old_slot_.resize(n);
  for (std::size_t g = 0; g < n; ++g)
    old_slot_[rank_start_[cell_rank_[cell_of_[g]]]++] = static_cast<std::int32_t>(g);

  // Every array, the ids too, moved to the new slots, each split over the threads.
  const std::vector<AlignedVector<double>*> arrays = grains.real_arrays();
  permute_scratch_.resize(n);
  permute_id_scratch_.resize(n);
  ThreadTeam& team = ThreadTeam::shared();
  const int threads = team.threads();
  for (AlignedVector<double>* a : arrays) {
    if (a->empty()) continue;
    team.run_split(threads, n, [&](int, std::size_t lo, std::size_t hi) {
      for (std::size_t k = lo; k < hi; ++k) permute_scratch_[k] = (*a)[old_slot_[k]];
    });
    a->swap(permute_scratch_);
  }
  team.run_split(threads, n, [&](int, std::size_t lo, std::size_t hi) {
    for (std::size_t k = lo; k < hi; ++k) permute_id_scratch_[k] = grains.id[old_slot_[k]];
  });
  grains.id.swap(permute_id_scratch_);
}

void NeighborList::search(const Grains& grains, const LeesEdwardsBox& box) {
  const std::size_t n = grains.size();
  const int threads = ThreadTeam::shared().threads();
  if (thread_pairs_.size() < static_cast<std::size_t>(threads)) thread_pairs_.resize(threads);
  row_count_.assign(n + 1, 0);
  const double skin = skin_;
  const double* x = grains.x.data();
  const double* y = grains.y.data();
  const double* radius = grains.radius.data();
  search_parts_ = threads;
  ThreadTeam::shared().run(threads, [&](int t) {
    // A static split, so the list does not depend on which thread found which pair: build()
    // concatenates the parts, in grain order, by the same shares.
    const auto [lo, hi] = split_range(n, t, threads);
    AlignedVector<std::int32_t>& out = thread_pairs_[t].partner;
    std::size_t count = 0;
    for (std::size_t i = lo; i < hi; ++i) {
      const std::int32_t cell = cell_of_[i];
      const std::int32_t column = cell % grid_.nx, row = cell / grid_.nx;
      const double xi = x[i], yi = y[i], reach_i = radius[i] + skin;
      const auto self = static_cast<std::int32_t>(i);
      const std::size_t before = count;
      for_each_stencil_range(grid_, box, column, row, [&](const StencilRange& r) {
        const std::int32_t k0 = cell_start_[r.first], k1 = cell_start_[r.last + 1];
        const std::size_t room = count + static_cast<std::size_t>(k1 - k0);
        if (out.size() < room) out.resize(2 * room + 64);
        // The stencil knows each range's image, so the separation is a plain difference (for a
        // pair within the list radius it is the minimum image separation() forms). The partner
        // is stored unconditionally and kept by advancing the count: no branch to mispredict.
        const double ox = r.shift_x - xi, oy = r.shift_y - yi;
        for (std::int32_t k = k0; k < k1; ++k) {
          const std::int32_t j = cell_members_[k];
          const double dx = binned_x_[k] + ox, dy = binned_y_[k] + oy;
          const double reach = reach_i + binned_radius_[k];
          out[count] = j;
          count += (j > self) & (dx * dx + dy * dy < reach * reach);
        }
      });
      row_count_[i + 1] = static_cast<std::int64_t>(count - before);
    }
  });
}

void NeighborList::collect_history(const Grains& grains) {
  const std::size_t n = grains.size();
  history_start_.assign(n + 1, 0);
  if (!friction_ || spring.size() != pairs()) return;
  for (std::size_t p = 0; p < pairs(); ++p) {
    if (spring[p] == 0.0) continue;
    ++history_start_[grains.id[pair_i[p]] + 1];
    ++history_start_[grains.id[pair_j[p]] + 1];
  }
  for (std::size_t a = 0; a < n; ++a) history_start_[a + 1] += history_start_[a];
  history_other_.resize(history_start_[n]);
  history_spring_.resize(history_start_[n]);
  row_count_.assign(history_start_.begin(), history_start_.end() - 1);  // fill cursors
  for (std::size_t p = 0; p < pairs(); ++p) {
    if (spring[p] == 0.0) continue;
    const std::int64_t a = grains.id[pair_i[p]], b = grains.id[pair_j[p]];
    history_other_[row_count_[a]] = b;
    history_spring_[row_count_[a]++] = spring[p];
    history_other_[row_count_[b]] = a;
    history_spring_[row_count_[b]++] = spring[p];
  }
}

void NeighborList::carry_history(const Grains& grains, const ContactParameters& law, bool by_slot) {
  const std::size_t n = grains.size();
  const bool friction = friction_;
  const bool permuted = old_slot_.size() == n;
  const bool old_springs = old_spring_.size() == old_pair_j_.size();
  // The damping depends only on the pair's masses and the law, so a pair that was listed before
  // keeps its value (the same bits pair_damping would give) and only new pairs take a root.
  const bool old_dampings = by_slot && old_damping_.size() == old_pair_j_.size() &&
                            damping_ratio_ == law.damping_ratio &&
                            damping_stiffness_ == law.normal_stiffness;
  const auto carry_rows = [&](int, std::size_t lo, std::size_t hi) {
    for (std::size_t i = lo; i < hi; ++i) {
      for (std::int64_t p = row_start[i]; p < row_start[i + 1]; ++p) {
        const std::int32_t j = pair_j[p];
        double carried_spring = 0.0, carried_damping = -1.0;
        if (by_slot) {
          const std::int32_t oi = permuted ? old_slot_[i] : static_cast<std::int32_t>(i);
          const std::int32_t oj = permuted ? old_slot_[j] : j;
          const std::int32_t a = std::min(oi, oj), b = std::max(oi, oj);
          for (std::int64_t q = old_row_start_[a]; q < old_row_start_[a + 1]; ++q) {
            if (old_pair_j_[q] != b) continue;
            if (friction && old_springs) carried_spring = old_spring_[q];
            if (old_dampings) carried_damping = old_damping_[q];
            break;
          }
        } else if (friction) {
          const std::int64_t id_i = grains.id[i], id_j = grains.id[j];
          for (std::int64_t h = history_start_[id_i]; h < history_start_[id_i + 1]; ++h)
            if (history_other_[h] == id_j) carried_spring = history_spring_[h];
        }
        if (friction) spring[p] = carried_spring;
        damping[p] = carried_damping >= 0.0 ? carried_damping
                                            : pair_damping(law.damping_ratio, law.normal_stiffness,
                                                           grains.mass[i], grains.mass[j]);
      }
    }
  };
  ThreadTeam& team = ThreadTeam::shared();
  team.run_split(team.threads(), n, carry_rows);
  damping_ratio_ = law.damping_ratio;
  damping_stiffness_ = law.normal_stiffness;
}

void NeighborList::build(Grains& grains, const LeesEdwardsBox& box, const ContactParameters& law,
                         bool sort) {
  const std::size_t n = grains.size();
  grid_ = CellGrid::over(box, list_radius());
  if (!grid_.valid()) {
    throw InputError(
        "cell too small for the neighbour stencil: L = " + std::to_string(box.length) +
        " d, H = " + std::to_string(box.height) + " d; both must hold at least 4 and 3 " +
        "list radii (largest diameter + skin = " + std::to_string(list_radius()) + " d)");
  }
  // History travels by slot when the list being replaced was built by this object on these very
  // grains (the usual case); otherwise (a checkpoint load, a permutation done elsewhere) by id.
  const bool by_slot = row_start.size() == n + 1 && built_ids_.size() == n &&
                       std::equal(built_ids_.begin(), built_ids_.end(), grains.id.begin());
  if (!by_slot) collect_history(grains);  // keyed by id, before any slot changes
  old_row_start_.swap(row_start);
  old_pair_j_.swap(pair_j);
  old_spring_.swap(spring);
  old_damping_.swap(damping);

  bin_rows(grains);
  old_slot_.clear();
  if (sort) {
    sort_along_curve(grains);
    bin_rows(grains);  // the slots changed
  }
  search(grains, box);

  row_start.resize(n + 1);
  row_start[0] = 0;
  for (std::size_t i = 0; i < n; ++i) row_start[i + 1] = row_start[i] + row_count_[i + 1];
  const std::size_t total = static_cast<std::size_t>(row_start[n]);
  pair_i.resize(total);
  pair_j.resize(total);
  damping.resize(total);
  if (friction_)
    spring.resize(total);
  else
    spring.clear();
  size_pair_forces();
  const int parts = search_parts_;
  ThreadTeam::shared().run(parts, [&](int t) {
    // Each part's rows are one run of the list, starting at its first grain's row.
    const auto [lo, hi] = split_range(n, t, parts);
    const AlignedVector<std::int32_t>& found = thread_pairs_[t].partner;
    const std::int64_t first = row_start[lo];
    std::copy(found.begin(), found.begin() + (row_start[hi] - first), pair_j.begin() + first);
    for (std::size_t i = lo; i < hi; ++i)
      std::fill(pair_i.begin() + row_start[i], pair_i.begin() + row_start[i + 1],
                static_cast<std::int32_t>(i));
  });
  carry_history(grains, law, by_slot);
  set_contact_distances(grains);
  index_far(n);
  clear_force_sums(n);  // the forces are zero until the next pair pass, and so are their sums
  built_ids_.assign(grains.id.begin(), grains.id.end());

  strain_since_build = 0;
  servo_log_since_build = 0;
  ++builds;
  std::fill(grains.skin_ux.begin(), grains.skin_ux.end(), 0.0);
  std::fill(grains.skin_uy.begin(), grains.skin_uy.end(), 0.0);
}

void NeighborList::set_contact_distances(const Grains& grains) {
  if (friction_) {
    contact_distance.clear();  // the frictional pair loop adds the radii it reads anyway
    return;
  }
  contact_distance.resize(pairs());
  const double* radius = grains.radius.data();
  const auto sum_radii = [&](int, std::size_t first, std::size_t last) {
    for (std::size_t p = first; p < last; ++p)
      contact_distance[p] = radius[pair_i[p]] + radius[pair_j[p]];
  };
  ThreadTeam& team = ThreadTeam::shared();
  team.run_split(team.threads(), pairs(), sum_radii);
}

void NeighborList::index_far(std::size_t n) {
  constexpr auto kSegment = static_cast<std::int32_t>(kForceSegment);
  // The far records in pair order (so by segment), and where each segment's records begin.
  const std::size_t segments = force_segment_count(n);
  far_start.assign(segments + 1, 0);
  far_pair.clear();
  for (std::size_t p = 0; p < pairs(); ++p) {
    if (!crosses_segments(pair_i[p], pair_j[p])) continue;
    ++far_start[pair_i[p] / kForceSegment + 1];
    far_pair.push_back(static_cast<std::int32_t>(p));
  }
  for (std::size_t s = 0; s < segments; ++s) far_start[s + 1] += far_start[s];
  // Each pair's j term's record in its segment's sums (SegmentSums::pair_slot): j's place in the
  // segment, then for the far pairs their own records after the segment's grains.
  pair_slot.resize(pairs());
  for (std::size_t p = 0; p < pairs(); ++p)
    pair_slot[p] = pair_j[p] - pair_i[p] / kSegment * kSegment;
  for (std::size_t r = 0; r < far_pair.size(); ++r) {
    const auto p = static_cast<std::size_t>(far_pair[r]);
    const std::int64_t rank = static_cast<std::int64_t>(r) - far_start[pair_i[p] / kForceSegment];
    pair_slot[p] = static_cast<std::int32_t>(kForceSegment + static_cast<std::size_t>(rank));
  }
  // A counting sort of the far pairs by j; each j's pairs stay in list order.
  row_count_.assign(n + 1, 0);
  for (const std::int32_t p : far_pair) ++row_count_[pair_j[p] + 1];
  for (std::size_t g = 0; g < n; ++g) row_count_[g + 1] += row_count_[g];
  far_grain.resize(far_pair.size());
  far_slot.resize(far_pair.size());
  for (std::size_t r = 0; r < far_pair.size(); ++r) {
    const std::int32_t j = pair_j[far_pair[r]];
    const std::int64_t k = row_count_[j]++;
    far_grain[k] = j;
    far_slot[k] = static_cast<std::int32_t>(r);
  }
}

void NeighborList::clear_force_sums(std::size_t n) {
  near_fx.assign(n, 0.0);
  near_fy.assign(n, 0.0);
  near_ft.assign(friction_ ? n : 0, 0.0);
  far_force.assign(far_pair.size() * far_record_size(), 0.0);
}

bool NeighborList::force_sums_fit(std::size_t n) const {
  return near_fx.size() == n && near_fy.size() == n && near_ft.size() == (friction_ ? n : 0) &&
         far_force.size() == far_pair.size() * far_record_size();
}

void NeighborList::size_pair_forces() {
  const std::size_t total = store_pair_forces_ ? pairs() : 0;
  fx.assign(total, 0.0);
  fy.assign(total, 0.0);
  ft.assign(friction_ ? total : 0, 0.0);
}

void NeighborList::index_pairs(const Grains& grains) {
  const std::size_t n = grains.size();
  row_start.assign(n + 1, 0);
  for (std::size_t p = 0; p < pairs(); ++p) ++row_start[pair_i[p] + 1];
  for (std::size_t g = 0; g < n; ++g) row_start[g + 1] += row_start[g];
  index_far(n);
  set_contact_distances(grains);
  if (!store_pair_forces_ || fx.size() != pairs()) size_pair_forces();
  // The pairs came from elsewhere: the next build carries their history by id.
  built_ids_.clear();
}

void NeighborList::sum_stored_forces(std::size_t n) {
  clear_force_sums(n);
  if (!stores_pair_forces()) return;
  // By the pair pass's own function: the same bits.
  const SegmentSums sums{near_fx.data(),   near_fy.data(),   near_ft.data(),
                         far_force.data(), far_start.data(), pair_slot.data()};
  const PairForceSource source{fx.data(), fy.data(), friction_ ? ft.data() : nullptr};
  AlignedVector<double> terms(far_record_size() *
                              segment_term_records(far_start.data(), force_segment_count(n)));
  for (std::size_t first = 0; first < n; first += kForceSegment) {
    const std::size_t last = std::min(n, first + kForceSegment);
    if (friction_)
      sum_segment<true>(row_start.data(), source, first, last, sums, terms.data());
    else
      sum_segment<false>(row_start.data(), source, first, last, sums, terms.data());
  }
}

}  // namespace shearcell
