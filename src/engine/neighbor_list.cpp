#include "src/engine/neighbor_list.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "src/core/errors.h"

namespace shearcell {

bool NeighborList::needs_rebuild(double max_skin_displacement_sq) const {
  const double u_max = std::sqrt(max_skin_displacement_sq);
  const double servo = servo_log_since_build;
  const double transverse_reach = (max_diameter_ + 2.0 * u_max) * (1.0 + servo);
  const double change = 2.0 * u_max + (strain_since_build + servo) * transverse_reach;
  return change >= skin_;
}

void NeighborList::bin(const Grains& grains, const LeesEdwardsBox& box) {
  grid_ = CellGrid::over(box, list_radius());
  if (!grid_.valid()) {
    throw InputError("cell too small for the neighbour stencil: L = " + std::to_string(box.length) +
                     " d, H = " + std::to_string(box.height) + " d; both must hold at least 4 and 3 " +
                     "list radii (largest diameter + skin = " + std::to_string(list_radius()) + " d)");
  }
  // Cells are numbered along the Hilbert curve, so a counting sort by cell is a spatial sort.
  const std::int32_t cells = grid_.count();
  std::uint32_t order = 1;
  while (order < static_cast<std::uint32_t>(std::max(grid_.nx, grid_.ny))) order *= 2;
  std::vector<std::pair<std::uint64_t, std::int32_t>> keys(cells);
  for (std::int32_t r = 0; r < grid_.ny; ++r)
    for (std::int32_t c = 0; c < grid_.nx; ++c)
      keys[r * grid_.nx + c] = {hilbert_index(c, r, order), r * grid_.nx + c};
  std::sort(keys.begin(), keys.end());
  cell_rank_.resize(cells);
  for (std::int32_t k = 0; k < cells; ++k) cell_rank_[keys[k].second] = k;

  const std::size_t n = grains.size();
  cell_of_.resize(n);
  for (std::size_t g = 0; g < n; ++g)
    cell_of_[g] = cell_rank_[grid_.row(grains.y[g]) * grid_.nx + grid_.column(grains.x[g])];
  cell_start_.assign(cells + 1, 0);
  for (std::size_t g = 0; g < n; ++g) ++cell_start_[cell_of_[g] + 1];
  for (std::int32_t k = 0; k < cells; ++k) cell_start_[k + 1] += cell_start_[k];
  cell_members_.resize(n);
  order_.assign(cell_start_.begin(), cell_start_.end() - 1);  // fill cursors
  for (std::size_t g = 0; g < n; ++g) cell_members_[order_[cell_of_[g]]++] = static_cast<std::int32_t>(g);
}

void NeighborList::collect_history(const Grains& grains) {
  const std::size_t n = grains.size();
  history_start_.assign(n + 1, 0);
  if (!friction_) return;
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

void NeighborList::build(Grains& grains, const LeesEdwardsBox& box, const ContactParameters& law,
                         bool sort) {
  collect_history(grains);  // keyed by id, before any slot changes
  bin(grains, box);
  const std::size_t n = grains.size();
  if (sort) {
    grains.permute(cell_members_);
    // After the permutation slot k holds the k-th grain in cell order.
    for (std::size_t k = 0; k < n; ++k) cell_members_[k] = static_cast<std::int32_t>(k);
    for (std::int32_t c = 0; c < grid_.count(); ++c)
      for (std::int32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) cell_of_[k] = c;
  }

  // Cell ranks back to (column, row) for the stencil.
  cell_column_row_.resize(grid_.count());
  for (std::int32_t cell = 0; cell < grid_.count(); ++cell) cell_column_row_[cell_rank_[cell]] = cell;

  const double skin = skin_;
  const double* x = grains.x.data();
  const double* y = grains.y.data();
  const double* radius = grains.radius.data();
  auto for_each_partner = [&](std::size_t i, auto&& emit) {
    const std::int32_t cell = cell_column_row_[cell_of_[i]];
    const std::int32_t column = cell % grid_.nx, row = cell / grid_.nx;
    for_each_stencil_cell(grid_, box, column, row, [&](std::int32_t neighbour_cell) {
      const std::int32_t k = cell_rank_[neighbour_cell];
      for (std::int32_t m = cell_start_[k]; m < cell_start_[k + 1]; ++m) {
        const std::int32_t j = cell_members_[m];
        if (j <= static_cast<std::int32_t>(i)) continue;
        const PairSeparation s = separation(box, x[i], y[i], x[j], y[j]);
        const double reach = radius[i] + radius[j] + skin;
        if (s.dx * s.dx + s.dy * s.dy < reach * reach) emit(j);
      }
    });
  };

  row_count_.assign(n + 1, 0);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t count = 0;
    for_each_partner(i, [&](std::int32_t) { ++count; });
    row_count_[i + 1] = count;
  }
  row_start.resize(n + 1);
  row_start[0] = 0;
  for (std::size_t i = 0; i < n; ++i) row_start[i + 1] = row_start[i] + row_count_[i + 1];
  const std::size_t total = static_cast<std::size_t>(row_start[n]);
  pair_i.resize(total);
  pair_j.resize(total);
  damping.resize(total);
  fx.assign(total, 0.0);
  fy.assign(total, 0.0);
  if (friction_) {
    spring.resize(total);
    ft.assign(total, 0.0);
  } else {
    spring.clear();
    ft.clear();
  }
  const bool friction = friction_;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t p = row_start[i];
    const std::int64_t id_i = grains.id[i];
    for_each_partner(i, [&](std::int32_t j) {
      pair_i[p] = static_cast<std::int32_t>(i);
      pair_j[p] = j;
      damping[p] = pair_damping(law.damping_ratio, law.normal_stiffness, grains.mass[i], grains.mass[j]);
      if (friction) {
        double carried = 0.0;
        const std::int64_t id_j = grains.id[j];
        for (std::int64_t h = history_start_[id_i]; h < history_start_[id_i + 1]; ++h)
          if (history_other_[h] == id_j) carried = history_spring_[h];
        spring[p] = carried;
      }
      ++p;
    });
  }
  index_pairs(n);
  strain_since_build = 0;
  servo_log_since_build = 0;
  ++builds;
  std::fill(grains.skin_ux.begin(), grains.skin_ux.end(), 0.0);
  std::fill(grains.skin_uy.begin(), grains.skin_uy.end(), 0.0);
}

void NeighborList::index_pairs(std::size_t n) {
  row_start.assign(n + 1, 0);
  col_start.assign(n + 1, 0);
  for (std::size_t p = 0; p < pairs(); ++p) {
    ++row_start[pair_i[p] + 1];
    ++col_start[pair_j[p] + 1];
  }
  for (std::size_t g = 0; g < n; ++g) {
    row_start[g + 1] += row_start[g];
    col_start[g + 1] += col_start[g];
  }
  col_pairs.resize(pairs());
  row_count_.assign(col_start.begin(), col_start.end() - 1);  // fill cursors
  for (std::size_t p = 0; p < pairs(); ++p) col_pairs[row_count_[pair_j[p]]++] = static_cast<std::int64_t>(p);
}

}  // namespace shearcell
