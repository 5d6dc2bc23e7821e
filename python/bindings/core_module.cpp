// shearcell._core: the engine's analyses (src/analysis) for Python, through pybind11. The module
// is thin: it checks array shapes, wraps points into the cell and calls the same classes the
// engine's online and offline analyses call. Python-side names, defaults and docs live in
// python/shearcell/analysis.py.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernels/lees_edwards.h"
#include "src/analysis/delaunay.h"
#include "src/analysis/msd.h"
#include "src/analysis/pair_correlation.h"
#include "src/analysis/vortices.h"

namespace py = pybind11;

namespace shearcell {
namespace {

using RealArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

LeesEdwardsBox make_box(double length, double height, double offset, double shear_rate) {
  if (!(length > 0.0) || !(height > 0.0) || !std::isfinite(length) || !std::isfinite(height))
    throw std::invalid_argument("box: length and height must be finite and positive, got (" +
                                std::to_string(length) + ", " + std::to_string(height) + ")");
  if (!std::isfinite(offset) || !std::isfinite(shear_rate))
    throw std::invalid_argument("box: offset and shear_rate must be finite");
  // The cell keeps the offset in [0, L); any other value names the same lattice of images.
  const double reduced = offset - length * std::floor(offset / length);
  return {length, height, reduced < length ? reduced : 0.0, shear_rate};
}

/// Rows of an (N, 2) array as two columns.
void split_columns(const RealArray& points, const char* name, std::vector<double>& first,
                   std::vector<double>& second) {
  if (points.ndim() != 2 || points.shape(1) != 2)
    throw std::invalid_argument(std::string(name) + ": expected an array of shape (N, 2)");
  const auto view = points.unchecked<2>();
  const auto n = static_cast<std::size_t>(points.shape(0));
  first.resize(n);
  second.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    first[i] = view(i, 0);
    second[i] = view(i, 1);
  }
}

/// Brings every point into [0, L) x [0, H) through its Lees–Edwards images (x by offset and v_x by
/// gamma_dot H per crossing of y); a point already inside is left bit for bit as it is.
void wrap_points(const LeesEdwardsBox& box, std::vector<double>& x, std::vector<double>& y,
                 std::vector<double>& vx) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw std::invalid_argument("positions: row " + std::to_string(i) + " is not finite");
    if (x[i] >= 0.0 && x[i] <= box.length && y[i] >= 0.0 && y[i] <= box.height) continue;
    // Whole periods in y at once, so a far-away point costs one step and not many.
    const double periods = std::floor(y[i] / box.height);
    y[i] -= periods * box.height;
    x[i] -= periods * box.offset;
    vx[i] -= periods * box.image_velocity();
    wrap_into_cell(box, x[i], y[i], vx[i]);
  }
}

py::array_t<std::int32_t> triangle_array(const std::vector<std::array<std::int32_t, 3>>& rows) {
  py::array_t<std::int32_t> out({static_cast<py::ssize_t>(rows.size()), py::ssize_t{3}});
  auto view = out.mutable_unchecked<2>();
  for (std::size_t t = 0; t < rows.size(); ++t)
    for (int k = 0; k < 3; ++k) view(t, k) = rows[t][k];
  return out;
}

template <class T>
py::array_t<T> to_array(std::span<const T> values) {
  py::array_t<T> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

template <class T>
py::array_t<T> to_array(const std::vector<T>& values) {
  return to_array(std::span<const T>(values));
}

py::dict periodic_delaunay(const RealArray& points, double length, double height, double offset) {
  const LeesEdwardsBox box = make_box(length, height, offset, 0.0);
  std::vector<double> x, y;
  split_columns(points, "points", x, y);
  std::vector<double> unused_vx(x.size(), 0.0);
  wrap_points(box, x, y, unused_vx);
  PeriodicDelaunay delaunay;
  const PeriodicTriangulation& t = delaunay.triangulate(x, y, box);
  py::dict out;
  out["triangles"] = triangle_array(t.triangles);
  out["neighbors"] = triangle_array(t.neighbors);
  out["margin"] = delaunay.margin();
  return out;
}

py::dict detect_vortices(const RealArray& positions, const RealArray& velocities,
                         const RealArray& radii, double length, double height, double offset,
                         double shear_rate, const std::string& jamming_threshold) {
  const LeesEdwardsBox box = make_box(length, height, offset, shear_rate);
  std::vector<double> x, y, vx, vy;
  split_columns(positions, "positions", x, y);
  split_columns(velocities, "velocities", vx, vy);
  if (vx.size() != x.size())
    throw std::invalid_argument("velocities: " + std::to_string(vx.size()) + " rows for " +
                                std::to_string(x.size()) + " positions");
  std::vector<double> touching_radius;
  if (jamming_threshold == "touching") {
    if (radii.ndim() != 1 || static_cast<std::size_t>(radii.shape(0)) != x.size())
      throw std::invalid_argument("radii: expected one radius per grain (shape (N,))");
    touching_radius.assign(radii.data(), radii.data() + radii.shape(0));
  } else if (jamming_threshold != "all_edges") {
    throw std::invalid_argument("jamming_threshold: '" + jamming_threshold +
                                "' is not one of 'all_edges', 'touching'");
  }
  wrap_points(box, x, y, vx);
  PeriodicDelaunay delaunay;
  const PeriodicTriangulation& t = delaunay.triangulate(x, y, box);
  VortexDetector detector;
  detector.detect(x, y, vx, vy, box, t, touching_radius);
  const VortexSets sets = detector.vortex_sets();
  py::dict out;
  out["labels"] = to_array(detector.grain_label());
  out["vortex_offsets"] = to_array(sets.offsets);
  out["vortex_grains"] = to_array(sets.grains);
  out["vortex_sizes"] = to_array(detector.vortex_sizes());
  out["triangles"] = triangle_array(t.triangles);
  out["triangle_labels"] = to_array(detector.triangle_label());
  out["threshold"] = detector.mean_normal_velocity();
  out["edge_count"] = detector.edge_count();
  out["jammed_count"] = detector.jammed_count();
  return out;
}

PairWeight parse_weight(const std::string& text) {
  if (text == "probability") return PairWeight::Probability;
  if (text == "count") return PairWeight::Count;
  throw std::invalid_argument("pair_weight: '" + text + "' is not one of 'probability', 'count'");
}

PairDistance parse_distance(const std::string& text) {
  if (text == "centres") return PairDistance::Centres;
  if (text == "contact") return PairDistance::Contact;
  throw std::invalid_argument("pair_distance: '" + text + "' is not one of 'centres', 'contact'");
}

/// The engine's g(r) accumulator over snapshots given in units of the mean diameter.
class PairCorrelationBinding {
 public:
  explicit PairCorrelationBinding(const PairCorrelationOptions& options) : accumulator_(options) {}

  void add_snapshot(const RealArray& positions, double length, double height, double offset,
                    const IndexArray& vortex_offsets, const IndexArray& vortex_grains) {
    const LeesEdwardsBox box = make_box(length, height, offset, 0.0);
    split_columns(positions, "positions", x_, y_);
    std::vector<double> unused_vx(x_.size(), 0.0);
    wrap_points(box, x_, y_, unused_vx);
    offsets_.assign(vortex_offsets.data(), vortex_offsets.data() + vortex_offsets.size());
    grains_.assign(vortex_grains.data(), vortex_grains.data() + vortex_grains.size());
    if (!offsets_.empty() &&
        (offsets_.front() != 0 || offsets_.back() != static_cast<std::int32_t>(grains_.size())))
      throw std::invalid_argument("vortex_offsets: must start at 0 and end at len(vortex_grains)");
    for (std::size_t v = 1; v < offsets_.size(); ++v)
      if (offsets_[v] < offsets_[v - 1])
        throw std::invalid_argument("vortex_offsets: must not decrease");
    for (const std::int32_t g : grains_)
      if (g < 0 || static_cast<std::size_t>(g) >= x_.size())
        throw std::invalid_argument("vortex_grains: grain " + std::to_string(g) + " outside 0.." +
                                    std::to_string(x_.size() - 1));
    accumulator_.add_snapshot(x_, y_, box, VortexSets{offsets_, grains_});
  }

  py::dict result() const {
    const PairCorrelationResult r = accumulator_.result();
    py::dict out;
    out["r"] = to_array(r.bin_centre);
    out["g"] = to_array(r.g);
    out["all_pairs"] = to_array(r.all_pairs_per_window);
    out["same_vortex_pairs"] = to_array(r.same_pairs);
    out["self_all"] = r.self_all;
    out["self_same"] = r.self_same;
    out["self_g"] = r.self_g;
    out["vortex_size"] = r.vortex_size;
    out["vortex_size_err"] = r.vortex_size_err;
    out["block_vortex_size"] = to_array(r.block_vortex_size);
    out["snapshots"] = r.snapshots;
    return out;
  }

 private:
  PairCorrelationAccumulator accumulator_;
  std::vector<double> x_, y_;
  std::vector<std::int32_t> offsets_, grains_;
};

py::dict mean_square_displacement(const RealArray& displacement_y, double sample_interval,
                                  double window_length, double shear_rate, double fit_from,
                                  std::int64_t max_origins, std::int64_t lags_per_decade,
                                  std::int64_t blocks) {
  if (displacement_y.ndim() != 2 || displacement_y.shape(0) < 2)
    throw std::invalid_argument(
        "displacement_y: expected shape (T, N) with T >= 2 samples (rows) of N grains");
  const auto samples = static_cast<std::size_t>(displacement_y.shape(0));
  const auto grains = static_cast<std::size_t>(displacement_y.shape(1));
  MsdOptions o;
  o.sample_interval = sample_interval;
  o.window_length = window_length;
  o.shear_rate = shear_rate;
  o.fit_from = fit_from;
  o.max_origins = max_origins;
  o.lags_per_decade = lags_per_decade;
  o.blocks = blocks;
  MsdAccumulator accumulator(grains, o);
  const double* rows = displacement_y.data();
  for (std::size_t k = 0; k < samples; ++k) {
    accumulator.add_sample(static_cast<double>(k) * sample_interval,
                           std::span<const double>(rows + k * grains, grains));
  }
  const MsdResult r = accumulator.result();
  py::dict out;
  out["lag_time"] = to_array(r.lag_time);
  out["msd"] = to_array(r.msd);
  out["count"] = to_array(r.count);
  out["diffusivity"] = r.diffusivity;
  out["diffusivity_err"] = r.diffusivity_err;
  out["intercept"] = r.intercept;
  out["diffusivity_through_origin"] = r.diffusivity_through_origin;
  out["fit_points"] = r.fit_points;
  out["fit_from_time"] = r.fit_from_time;
  out["fit_until_time"] = r.fit_until_time;
  out["block_diffusivity"] = to_array(r.block_diffusivity);
  out["crossover_strain"] = r.crossover_strain;
  out["crossover_msd"] = r.crossover_msd;
  return out;
}

}  // namespace
}  // namespace shearcell

PYBIND11_MODULE(_core, m) {
  using namespace shearcell;
  m.doc() =
      "The shearcell engine's analyses (Delaunay, vortices, g(r), MSD); see shearcell.analysis";
  py::register_exception<std::invalid_argument>(m, "InputError", PyExc_ValueError);

  m.def("periodic_delaunay", &periodic_delaunay, py::arg("points"), py::arg("length"),
        py::arg("height"), py::arg("offset"));
  m.def("detect_vortices", &detect_vortices, py::arg("positions"), py::arg("velocities"),
        py::arg("radii"), py::arg("length"), py::arg("height"), py::arg("offset"),
        py::arg("shear_rate"), py::arg("jamming_threshold"));
  m.def("mean_square_displacement", &mean_square_displacement, py::arg("displacement_y"),
        py::arg("sample_interval"), py::arg("window_length"), py::arg("shear_rate"),
        py::arg("fit_from"), py::arg("max_origins"), py::arg("lags_per_decade"), py::arg("blocks"));
  m.def(
      "vortex_size",
      [](const RealArray& r, const RealArray& g, double self_g) {
        if (r.ndim() != 1 || g.ndim() != 1 || r.shape(0) != g.shape(0))
          throw std::invalid_argument("vortex_size: r and g must be 1-D of equal length");
        return PairCorrelationAccumulator::vortex_size(
            std::span<const double>(r.data(), static_cast<std::size_t>(r.shape(0))),
            std::span<const double>(g.data(), static_cast<std::size_t>(g.shape(0))), self_g);
      },
      py::arg("r"), py::arg("g"), py::arg("self_g"));

  m.def("reference_interval", &reference_interval, py::arg("grains"), py::arg("snapshots"),
        py::arg("pair_budget"));

  py::class_<PairCorrelationBinding>(m, "PairCorrelation")
      .def(py::init([](double r_max, double bin_width, bool self_pairs, const std::string& weight,
                       const std::string& distance, std::int64_t expected_snapshots,
                       std::int64_t blocks, double exact_within, std::int64_t reference_every,
                       const std::string& far_pairs, std::int64_t near_every) {
             if (!(exact_within >= 0))
               throw std::invalid_argument("exact_pairs_within: must be >= 0");
             if (reference_every < 1) throw std::invalid_argument("reference_every: must be >= 1");
             if (near_every < 1) throw std::invalid_argument("near_pair_interval: must be >= 1");
             if (far_pairs != "homogeneous" && far_pairs != "counted")
               throw std::invalid_argument("far_pairs: '" + far_pairs +
                                           "' is not one of homogeneous, counted");
             PairCorrelationOptions o;
             o.r_max = r_max;
             o.bin_width = bin_width;
             o.self_pairs = self_pairs;
             o.weight = parse_weight(weight);
             o.distance = parse_distance(distance);
             o.expected_snapshots = expected_snapshots;
             o.blocks = blocks;
             o.exact_within = exact_within;
             o.reference_every = reference_every;
             o.far_pairs = far_pairs == "counted" ? FarPairs::Counted : FarPairs::Homogeneous;
             o.near_every = near_every;
             return PairCorrelationBinding(o);
           }),
           py::arg("r_max"), py::arg("bin_width"), py::arg("self_pairs"), py::arg("pair_weight"),
           py::arg("pair_distance"), py::arg("expected_snapshots"), py::arg("blocks"),
           py::arg("exact_within"), py::arg("reference_every"), py::arg("far_pairs"),
           py::arg("near_every"))
      .def("add_snapshot", &PairCorrelationBinding::add_snapshot, py::arg("positions"),
           py::arg("length"), py::arg("height"), py::arg("offset"), py::arg("vortex_offsets"),
           py::arg("vortex_grains"))
      .def("result", &PairCorrelationBinding::result);
}
