#pragma once
// Half Verlet list with a skin, built from a cell grid, stored flat: pair p joins grains
// pair_i[p] < pair_j[p] (slots), rows of equal i are contiguous, and each pair's contact history
// (the tangential spring) lives beside it so that it streams with it. Beside the grains: each
// grain's sum of the terms of the pairs within its force segment (segment_sums.h, kForceSegment),
// written by the pair pass; the forces of the pairs whose j lies in another segment than i, one
// record each (`far_force`), and their index by j (`far_grain`, `far_slot`). Per-pair forces are
// kept only on request (`store_pair_forces`): the step itself sums them while they are in cache.
//
// The rebuild test is measured relative to the affine shear flow (see `needs_rebuild`), so the
// rebuild interval does not shrink as the cell grows.
#include <cstdint>
#include <vector>

#include "kernels/cell_grid.h"
#include "kernels/contact_law.h"
#include "kernels/lees_edwards.h"
#include "kernels/segment_sums.h"
#include "src/core/aligned_vector.h"
#include "src/core/grains.h"

namespace shearcell {

class NeighborList {
 public:
  void configure(double skin, double max_diameter, bool friction, bool store_pair_forces) {
    skin_ = skin;
    max_diameter_ = max_diameter;
    friction_ = friction;
    store_pair_forces_ = store_pair_forces;
  }
  /// Whether fx, fy and ft hold every pair's force from the last pair pass.
  bool stores_pair_forces() const { return store_pair_forces_ && fx.size() == pairs(); }
  /// Doubles per far-force record for this list's law (kFarRecord).
  std::size_t far_record_size() const { return friction_ ? kFarRecord<true> : kFarRecord<false>; }
  double skin() const { return skin_; }
  double list_radius() const { return max_diameter_ + skin_; }

  /// Builds the list for the current positions. With `sort`, grains are first permuted along the
  /// Hilbert curve of the cells. Contact history is carried over by grain identity, so it survives
  /// both the rebuild and the re-sort. Within a row, partners are in stencil order (the pair set
  /// and its order depend only on the positions and slots, never on the thread count). Throws
  /// InputError when the cell is too small for the stencil.
  void build(Grains& grains, const LeesEdwardsBox& box, const ContactParameters& law, bool sort);

  /// True when some pair missing from the list could be touching. A pair's separation changes by
  /// the two grains' non-affine displacements (each at most u_max), by the affine drift
  /// gamma_dot |r_y| per unit time and by the servo's remap of r_y. A pair that touches at the end
  /// has |r_y| <= d_max there, so |r_y| <= (d_max + 2 u_max)(1 + servo) all along, and the
  /// separation changed by at most 2 u_max + (strain + servo) (d_max + 2 u_max)(1 + servo).
  /// Image pairs across the y boundary obey the same bound since separations are always formed
  /// with the current offset.
  bool needs_rebuild(double max_skin_displacement_sq) const;

  /// Accumulated since the last build by the engine: shear strain and sum |ln(H_new / H_old)|.
  double strain_since_build = 0;
  double servo_log_since_build = 0;
  std::int64_t builds = 0;

  std::size_t pairs() const { return pair_i.size(); }

  AlignedVector<std::int32_t> pair_i, pair_j;
  AlignedVector<double> damping;  ///< eta_n per pair
  AlignedVector<double> spring;   ///< tangential spring xi (frictional only)
  /// R_i + R_j per pair (frictionless only: PairForceInput::contact_distance).
  AlignedVector<double> contact_distance;
  /// Per pair, only when stored (stores_pair_forces): force on j from i, and the tangential
  /// force on j along t (frictional only). Otherwise empty.
  AlignedVector<double> fx, fy, ft;
  AlignedVector<std::int64_t> row_start;
  /// Per grain: the sum of its terms of the pairs within its force segment (force on it, and the
  /// sum of F_t; frictional only), as the last pair pass left them. A frictional grain pass adds
  /// the far terms to them in place (integrate.h); between steps they are always the pair pass's.
  AlignedVector<double> near_fx, near_fy, near_ft;
  /// The forces of the pairs whose j lies in a later force segment than i ("far" pairs), as the
  /// last pair pass left them: records of kFarRecord doubles in pair order, record r for pair
  /// far_pair[r], segment s's records from far_start[s] (SegmentSums).
  AlignedVector<double> far_force;
  AlignedVector<std::int64_t> far_start;
  AlignedVector<std::int32_t> far_pair;
  /// The far pairs by j: (j, record), sorted by j, then pair.
  AlignedVector<std::int32_t> far_grain, far_slot;
  /// Per pair, where the segment sums put its j term (SegmentSums::pair_slot).
  AlignedVector<std::int32_t> pair_slot;

  /// Rebuilds the derived indices (rows, far pairs) and the contact distances from pair_i/pair_j
  /// and the grains, e.g. after a checkpoint load; the near sums and far records are left as they
  /// are, to be loaded or recomputed.
  void index_pairs(const Grains& grains);
  /// The near sums and far records from the stored per-pair forces (stores_pair_forces), bit for
  /// bit as the pair pass forms them.
  void sum_stored_forces(std::size_t grain_count);
  /// The sizes the near sums and far records must have for this list (a check of loaded ones).
  bool force_sums_fit(std::size_t grain_count) const;

  /// The grains as the pair pass reads them (grain_view.h, GrainView): engine scratch, written
  /// by the grain pass and refreshed before any other pair pass.
  AlignedVector<double> grain_view;

 private:
  /// Per-thread output of the candidate search: the partners of the thread's grains, in order.
  struct ThreadPairs {
    AlignedVector<std::int32_t> partner;
  };
  void bin_rows(const Grains& grains);
  void sort_along_curve(Grains& grains);
  void search(const Grains& grains, const LeesEdwardsBox& box);
  void carry_history(const Grains& grains, const ContactParameters& law, bool by_slot);
  void collect_history(const Grains& grains);
  void set_contact_distances(const Grains& grains);
  void index_far(std::size_t grain_count);
  void clear_force_sums(std::size_t grain_count);
  void size_pair_forces();

  double skin_ = 0.3, max_diameter_ = 1.2;
  bool friction_ = true;
  bool store_pair_forces_ = true;
  CellGrid grid_;
  // Grains binned row-major by cell (so a stencil row's cells are one contiguous run), with
  // copies of their positions and radii in that order for the candidate search.
  AlignedVector<std::int32_t> cell_of_, cell_start_, cell_members_;
  AlignedVector<double> binned_x_, binned_y_, binned_radius_;
  // The Hilbert ranks of the cells, recomputed only when the grid's shape changes.
  AlignedVector<std::int32_t> cell_rank_;
  std::int32_t ranked_nx_ = 0, ranked_ny_ = 0;
  AlignedVector<std::int32_t> order_, rank_start_;
  AlignedVector<double> permute_scratch_;
  AlignedVector<std::int64_t> permute_id_scratch_;
  std::vector<ThreadPairs> thread_pairs_;
  int search_parts_ = 1;  ///< the split of the last candidate search
  AlignedVector<std::int64_t> row_count_;
  // The list being replaced, kept for the history and damping it carries over. `old_slot_[s]` is
  // the slot grain s held when it was built (the sort permutes slots); `built_ids_` are the ids of
  // the slots at that build, so a list whose grains were touched since (a checkpoint load, a
  // permutation outside build) is recognised and its history carried by id instead.
  AlignedVector<std::int64_t> old_row_start_;
  AlignedVector<std::int32_t> old_pair_j_, old_slot_;
  AlignedVector<double> old_spring_, old_damping_;
  AlignedVector<std::int64_t> built_ids_;
  double damping_ratio_ = -1, damping_stiffness_ = -1;  ///< the law `damping` was computed with
  // Contact history keyed by grain id (the fallback): for id a, entries [history_start_[a],
  // history_start_[a+1]) hold (other id, spring) of each loaded contact, stored under both ids.
  AlignedVector<std::int64_t> history_start_, history_other_;
  AlignedVector<double> history_spring_;
};

}  // namespace shearcell
