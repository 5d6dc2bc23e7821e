#include "src/engine/scene_builder.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <vector>

#include "src/core/errors.h"
#include "src/engine/contact_model.h"

namespace shearcell {

ContactParameters make_contact_parameters(double stiffness, double restitution, double friction,
                                          double tangential_ratio) {
  ContactParameters c;
  c.normal_stiffness = stiffness;
  c.tangential_stiffness = tangential_ratio * stiffness;
  c.friction = friction;
  c.damping_ratio = damping_ratio_for_restitution(restitution);
  return c;
}

void make_grains(Grains& grains, std::span<const double> diameters, bool rotation) {
  grains.resize(diameters.size(), rotation);
  for (std::size_t k = 0; k < diameters.size(); ++k) {
    const double d = diameters[k];
    grains.radius[k] = 0.5 * d;
    grains.mass[k] = std::numbers::pi * d * d / 4.0;
    grains.inv_mass[k] = 1.0 / grains.mass[k];
    if (rotation) grains.inv_inertia[k] = 8.0 / (grains.mass[k] * d * d);
    grains.id[k] = static_cast<std::int64_t>(k);
  }
}

std::vector<double> draw_diameters(std::int64_t count, double polydispersity,
                                   std::mt19937_64& rng) {
  std::vector<double> d(count);
  // Our own map from 64 random bits to [0, 1): std::uniform_real_distribution is not specified
  // bit for bit across standard libraries, and the seed must mean the same scene everywhere.
  for (auto& v : d) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    v = 1.0 + polydispersity * (2.0 * u - 1.0);
  }
  return d;
}

void place_randomly(Grains& grains, double length, double height, std::mt19937_64& rng) {
  const std::size_t n = grains.size();
  const double dmax = 2.0 * *std::max_element(grains.radius.begin(), grains.radius.end());
  const int nx = std::max(1, static_cast<int>(length / dmax));
  const int ny = std::max(1, static_cast<int>(height / dmax));
  const double wx = length / nx, wy = height / ny;
  std::vector<std::vector<std::int32_t>> cells(static_cast<std::size_t>(nx) * ny);
  std::vector<std::int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return grains.radius[a] > grains.radius[b]; });
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  for (std::int32_t g : order) {
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const double x = uniform() * length, y = uniform() * height;
      const int cx = std::min(nx - 1, static_cast<int>(x / wx));
      const int cy = std::min(ny - 1, static_cast<int>(y / wy));
      bool free = true;
      for (int dy = -1; dy <= 1 && free; ++dy)
        for (int dx = -1; dx <= 1 && free; ++dx) {
          const int c = ((cx + dx) % nx + nx) % nx + (((cy + dy) % ny + ny) % ny) * nx;
          for (std::int32_t o : cells[c]) {
            double sx = grains.x[o] - x, sy = grains.y[o] - y;
            sx -= length * std::nearbyint(sx / length);
            sy -= height * std::nearbyint(sy / height);
            const double reach = grains.radius[o] + grains.radius[g];
            if (sx * sx + sy * sy < reach * reach) {
              free = false;
              break;
            }
          }
        }
      if (free) {
        grains.x[g] = x;
        grains.y[g] = y;
        cells[cx + cy * nx].push_back(g);
        placed = true;
      }
    }
    if (!placed)
      throw RunError("random placement failed: the initial packing is too dense to place grains");
  }
}

}  // namespace shearcell
