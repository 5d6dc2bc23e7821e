#include "src/config/config_schema.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include "src/core/quoted_string.h"
#include "src/core/shortest_text.h"

namespace shearcell::config_schema {
namespace {

constexpr double kNoBound = std::numeric_limits<double>::infinity();

Range at_least(double min) {
  return {min, kNoBound, false, false};
}
Range above(double min) {
  return {min, kNoBound, true, false};
}
Range between(double min, double max) {
  return {min, max, false, false};
}
Range above_up_to(double min, double max) {
  return {min, max, true, false};
}

// One builder per key type. Each takes the field pointer of exactly its type, so a row whose type
// does not match its field in SceneConfig does not compile.
KeySpec real(std::string_view name, double& (*field)(SceneConfig&), Range range,
             std::string_view symbol, std::string_view description) {
  return {name, field, range, symbol, {}, {}, description};
}
KeySpec integer(std::string_view name, std::int64_t& (*field)(SceneConfig&), Range range,
                std::string_view symbol, std::string_view description) {
  return {name, field, range, symbol, {}, {}, description};
}
KeySpec boolean(std::string_view name, bool& (*field)(SceneConfig&), std::string_view description) {
  return {name, field, {}, {}, {}, {}, description};
}
KeySpec choice(std::string_view name, std::string& (*field)(SceneConfig&),
               std::vector<std::string_view> choices, std::string_view description) {
  return {name, field, {}, {}, {}, std::move(choices), description};
}
/// A real that may be left out (absent in SceneConfig means "not set").
KeySpec optional_real(std::string_view name, std::optional<double>& (*field)(SceneConfig&),
                      Range range, std::string_view symbol, std::string_view description) {
  return {name, field, range, symbol, {}, {}, description};
}
KeySpec optional_integer(std::string_view name, std::optional<std::int64_t>& (*field)(SceneConfig&),
                         Range range, std::string_view symbol, std::string_view description) {
  return {name, field, range, symbol, {}, {}, description};
}
/// A real or the word `auto_word`, which SceneConfig holds as an empty optional.
KeySpec real_or_word(std::string_view name, std::optional<double>& (*field)(SceneConfig&),
                     Range range, std::string_view symbol, std::string_view auto_word,
                     std::string_view description) {
  return {name, field, range, symbol, auto_word, {}, description};
}

// The key's name and its field are written with the same tokens, so they cannot disagree.
#define SHEARCELL_KEY(section, member)                       \
#section "." #member, +[](SceneConfig & config) -> auto& { \
    return config.section.member;                            \
  }

std::vector<KeySpec> make_keys() {
  return {
      real(SHEARCELL_KEY(grains, diameter), above(0), "d", "mean diameter d (user length unit)"),
      real(SHEARCELL_KEY(grains, polydispersity), between(0, 0.5), "p",
           "diameters uniform in d (1 +/- p)"),
      real(SHEARCELL_KEY(grains, density), above(0), "rho", "2D density rho (mass per area)"),
      optional_integer(SHEARCELL_KEY(grains, count), between(2, 1e7), "N",
                       "number of grains; when absent it follows from the cell size"),

      real(SHEARCELL_KEY(contact, stiffness), between(10, 1e7), "k_n/P",
           "normal stiffness k_n / P (the paper's E = 1000 P)"),
      real(SHEARCELL_KEY(contact, restitution), above_up_to(0, 1), "e",
           "normal restitution e, the same for every pair of sizes"),
      real(SHEARCELL_KEY(contact, friction), between(0, 10), "mu",
           "Coulomb friction coefficient; 0 drops tangential springs and rotation"),
      real(SHEARCELL_KEY(contact, tangential_stiffness), above_up_to(0, 1), "k_t/k_n",
           "tangential stiffness k_t / k_n"),

      real(SHEARCELL_KEY(cell, height), between(3, 1e5), "H/d",
           "cell height H in mean diameters (a target: the cell adapts under pressure control)"),
      real(SHEARCELL_KEY(cell, aspect), between(0.05, 20), "L/H", "cell aspect ratio L / H"),

      real(SHEARCELL_KEY(flow, inertial_number), between(1e-6, 10), "I",
           "inertial number I; sets gamma_dot = I / t_i under pressure control"),
      real(SHEARCELL_KEY(flow, pressure), above(0), "P",
           "imposed normal stress P (sigma_yy, user stress unit)"),
      boolean(SHEARCELL_KEY(flow, pressure_control),
              "true: the cell height servoes sigma_yy to P; false: constant volume"),
      optional_real(SHEARCELL_KEY(flow, packing_fraction), between(0.05, 0.95), "phi",
                    "constant volume only: the packing fraction the grains are compressed to"),
      optional_real(SHEARCELL_KEY(flow, shear_rate), between(0, 1e9), "gamma_dot",
                    "constant volume only: the shear rate gamma_dot (user time unit)"),
      real(SHEARCELL_KEY(flow, servo_gain), between(1e-6, 1), "k_p t_i",
           "pressure servo gain k_p t_i in dH/dt / H = k_p (sigma_yy - P) / P, at stiffness 1000 "
           "(scaled by 1000 / stiffness)"),
      real(SHEARCELL_KEY(flow, servo_filter), between(0.1, 1000), "tau/t_c",
           "filter time of the servo's sigma_yy, in shortest contact durations"),

      real_or_word(SHEARCELL_KEY(run, steady_strain), between(0, 1e6), "strain", "auto",
                   "strain sheared before measuring; \"auto\" detects the steady state"),
      real(SHEARCELL_KEY(run, steady_strain_max), between(0.5, 1e6), "strain",
           "the most strain the \"auto\" steady-state detection may shear"),
      real(SHEARCELL_KEY(run, measure_strain), above_up_to(0, 1e7), "strain",
           "strain recorded after the steady state"),
      real(SHEARCELL_KEY(run, timestep), between(1e-4, 0.2), "dt/t_c",
           "time step as a fraction of the shortest contact duration"),
      integer(SHEARCELL_KEY(run, seed), at_least(0), "seed",
              "seed of every random choice (placement, sizes, snapshot times)"),
      integer(SHEARCELL_KEY(run, threads), between(0, 1024), "threads",
              "threads; 0 uses every core, at most one per 1,500 grains"),
      choice(SHEARCELL_KEY(run, precision), {"double", "mixed"},
             "\"double\", or \"mixed\" (double positions, float force arithmetic)"),

      real(SHEARCELL_KEY(neighbor, skin), between(0.01, 5), "skin/d",
           "Verlet skin, in mean diameters"),
      integer(SHEARCELL_KEY(neighbor, sort_interval), between(1, 1e5), "rebuilds",
              "neighbour-list rebuilds between re-sorts of the grains along the cell curve"),

      optional_real(SHEARCELL_KEY(output, frame_interval), at_least(0), "strain",
                    "strain between saved frames; absent or 0 saves none"),
      real(SHEARCELL_KEY(output, checkpoint_minutes), above(0), "minutes",
           "wall-clock minutes between checkpoints (a real number: 0.05 is 3 s)"),
      real(SHEARCELL_KEY(output, observable_interval), between(1, 1e6), "t/t_c",
           "contact durations between rows of the observable time series"),

      boolean(SHEARCELL_KEY(analysis, msd),
              "compute the mean squared displacement and the diffusivity during the run"),
      boolean(SHEARCELL_KEY(analysis, vortices), "compute the vortex statistics during the run"),
      integer(SHEARCELL_KEY(analysis, snapshots), between(1, 1e5), "snapshots",
              "snapshots used for the vortex statistics"),
      real(SHEARCELL_KEY(analysis, fit_from), between(0, 1e6), "t gamma_dot",
           "fit MSD = 2 D t for t gamma_dot above this"),
      real(SHEARCELL_KEY(analysis, bin_width), between(0.01, 10), "dr/d",
           "g(r) bin width, in mean diameters"),
      real(SHEARCELL_KEY(analysis, exact_pairs_within), between(0, 1e6), "r/d",
           "g(r) counts all the pairs closer than this (a cell list); beyond, its all-pairs "
           "counts are as analysis.far_pairs says"),
      integer(SHEARCELL_KEY(analysis, near_pair_interval), between(1, 1e5), "snapshots",
              "g(r) counts the pairs closer than analysis.exact_pairs_within in every this many "
              "snapshots (the first, then every k-th)"),
      choice(SHEARCELL_KEY(analysis, far_pairs), {"homogeneous", "counted"},
             "g(r)'s all-pairs counts beyond analysis.exact_pairs_within: the homogeneous count "
             "of each snapshot's cell, or pairs counted in reference snapshots"),
      real(SHEARCELL_KEY(analysis, reference_pairs), between(1, 1e15), "pairs",
           "with analysis.far_pairs = \"counted\": pair distances g(r)'s all-pairs reference "
           "histogram may count over the window, in as many evenly spaced snapshots as this "
           "allows (one at least)"),
      boolean(SHEARCELL_KEY(analysis, tracking),
              "track the vortices from frame to frame during the run (lifetime, rotation, drift, "
              "the grains' random-walk steps)"),
      real(SHEARCELL_KEY(analysis, track_interval), between(1e-4, 1e3), "strain",
           "strain between the frames whose vortices are tracked"),
      real(SHEARCELL_KEY(analysis, track_overlap), above_up_to(0, 1), "fraction",
           "a vortex continues the previous frame's vortex it shares most grains with when they "
           "are at least this fraction of its grains"),
      boolean(SHEARCELL_KEY(analysis, self_pairs),
              "g(r) counts a grain with itself (r = 0) when it is in a vortex"),
      choice(SHEARCELL_KEY(analysis, jamming_threshold), {"all_edges", "touching"},
             "a triangle is jammed below the mean relative normal velocity over all Delaunay "
             "edges, or over the edges whose grains touch"),
      choice(SHEARCELL_KEY(analysis, pair_weight), {"probability", "count"},
             "l weighs the distances by g(r) (same-vortex pairs over all pairs at r) or by the "
             "same-vortex pair count"),
      choice(SHEARCELL_KEY(analysis, pair_distance), {"centres", "contact"},
             "r in l = sum (r + d) w / sum w: the centre distance, or the gap from contact (centre "
             "distance - d)"),
  };
}

#undef SHEARCELL_KEY

bool is_integer_key(const KeySpec& spec) {
  return std::holds_alternative<std::int64_t& (*)(SceneConfig&)>(spec.field) ||
         std::holds_alternative<std::optional<std::int64_t>& (*)(SceneConfig&)>(spec.field);
}

std::string format_bound(double bound, bool integer) {
  if (integer && std::abs(bound) < 1e18) {
    return std::to_string(static_cast<std::int64_t>(bound));
  }
  return format_real(bound, false);
}

}  // namespace

bool Range::contains(double value) const {
  const bool above_min = min_exclusive ? value > min : value >= min;
  const bool below_max = max_exclusive ? value < max : value <= max;
  return above_min && below_max;  // false for nan
}

const std::vector<KeySpec>& keys() {
  static const std::vector<KeySpec> table = make_keys();
  return table;
}

const std::vector<std::string_view>& sections() {
  static const std::vector<std::string_view> names = [] {
    std::vector<std::string_view> result;
    for (const KeySpec& spec : keys()) {
      if (result.empty() || result.back() != spec.section()) result.push_back(spec.section());
    }
    return result;
  }();
  return names;
}

std::string allowed_text(const KeySpec& spec) {
  if (!spec.choices.empty()) {
    std::string text;
    for (std::size_t i = 0; i < spec.choices.size(); ++i) {
      if (i > 0) text += i + 1 == spec.choices.size() ? " or " : ", ";
      text += quote_string(spec.choices[i]);
    }
    return text;
  }
  if (std::holds_alternative<bool& (*)(SceneConfig&)>(spec.field)) return "true or false";

  const Range& range = spec.range;
  const bool integer = is_integer_key(spec);
  const std::string symbol(spec.symbol);
  std::string text;
  if (std::isfinite(range.min) && std::isfinite(range.max)) {
    text = format_bound(range.min, integer) + (range.min_exclusive ? " < " : " <= ") + symbol +
           (range.max_exclusive ? " < " : " <= ") + format_bound(range.max, integer);
  } else if (std::isfinite(range.min)) {
    text = symbol + (range.min_exclusive ? " > " : " >= ") + format_bound(range.min, integer);
  } else if (std::isfinite(range.max)) {
    text = symbol + (range.max_exclusive ? " < " : " <= ") + format_bound(range.max, integer);
  } else {
    text = integer ? "any integer" : "any finite number";
  }
  if (!spec.auto_word.empty()) text += ", or " + quote_string(spec.auto_word);
  return text;
}

std::string format_real(double value, bool as_toml_float) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";

  // The shortest form that reads back bit for bit.
  const std::string raw = shortest_text(value);

  // "1e+07" -> "1e7": shorter to read, and still a valid TOML float.
  std::string text;
  const std::size_t exponent_at = raw.find('e');
  if (exponent_at == std::string::npos) {
    text = raw;
  } else {
    text = raw.substr(0, exponent_at + 1);
    std::size_t digit = exponent_at + 1;
    if (digit < raw.size() && (raw[digit] == '+' || raw[digit] == '-')) {
      if (raw[digit] == '-') text += '-';
      ++digit;
    }
    while (digit + 1 < raw.size() && raw[digit] == '0') ++digit;
    text += raw.substr(digit);
  }
  if (as_toml_float && text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

std::string quote_string(std::string_view text) {
  return quoted_string(text);
}

}  // namespace shearcell::config_schema
