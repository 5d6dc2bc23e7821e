#include "src/engine/run_warnings.h"

#include <cmath>
#include <cstdio>
#include <variant>

namespace shearcell {
namespace {

std::string text(const io::SummaryJson& summary, std::string_view key) {
  const io::SummaryJson::Value* value = summary.find(key);
  if (value == nullptr) return {};
  if (const auto* s = std::get_if<std::string>(value)) return *s;
  return {};
}

std::string shown(double value) {
  if (!std::isfinite(value)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", value);
  return b;
}

std::string with_error(double value, double error) {
  if (!std::isfinite(error)) return shown(value);
  char b[32];
  std::snprintf(b, sizeof b, "%.2g", error);  // two significant digits are all an error has
  return shown(value) + " +/- " + b;
}

/// True when `value` is off `target` by more than the tolerance (errors not finite count as 0).
bool off_target(double value, double error, double target, TargetTolerance t) {
  if (!std::isfinite(value)) return false;
  const double e = std::isfinite(error) ? error : 0.0;
  return std::fabs(value - target) > t.standard_errors * e + t.relative * std::fabs(target);
}

void steady_warnings(const io::SummaryJson& s, const SceneConfig& c,
                     std::vector<std::string>& out) {
  if (text(s, "steady_end") != "cap") return;
  out.push_back(
      "steady state not detected: the transient ended at its cap, run.steady_strain_max "
      "= " +
      shown(c.run.steady_strain_max) +
      " strains, while phi or mu_eff still drifted beyond their noise; the window may "
      "hold part of the transient (raise run.steady_strain_max, or set "
      "run.steady_strain)");
}

void target_warnings(const io::SummaryJson& s, const SceneConfig& c, TargetTolerance t,
                     std::vector<std::string>& out) {
  if (!c.flow.pressure_control) return;
  const double p = s.number("pressure_ratio"), p_err = s.number("pressure_ratio_err");
  const std::string tolerance = "more than " + shown(t.standard_errors) + " standard errors plus " +
                                shown(100 * t.relative) + " %";
  if (off_target(p, p_err, 1.0, t))
    out.push_back("mean sigma_yy / P = " + with_error(p, p_err) + " is off the imposed 1 by " +
                  tolerance + ": the cell did not hold the normal stress (flow.inertial_number = " +
                  shown(c.flow.inertial_number) +
                  " may be beyond what the servo sustains; see flow.servo_gain)");
  const double i = s.number("inertial_number"), i_err = s.number("inertial_number_err");
  const double target = c.flow.inertial_number;
  if (off_target(i, i_err, target, t))
    out.push_back("measured I = " + with_error(i, i_err) +
                  " (from the mean sigma_yy) is off the target flow.inertial_number = " +
                  shown(target) + " by " + tolerance);
}

void msd_warnings(const io::SummaryJson& s, const SceneConfig& c, std::vector<std::string>& out) {
  if (!c.analysis.msd || !s.contains("diffusivity")) return;
  // The fit range is laid out with the window: a window lengthened on resume keeps it.
  const double layout = s.contains("measure_layout_strain") ? s.number("measure_layout_strain")
                                                            : c.run.measure_strain;
  const double fit_until = layout / 5.0;
  const std::string fit_range =
      "the fit of MSD = 2 D t + c needs t gamma_dot from analysis.fit_from = " +
      shown(c.analysis.fit_from) +
      " to a fifth of the window (run.measure_strain = " + shown(layout) +
      (layout != c.run.measure_strain ? " when it opened" : "") + " gives " + shown(fit_until) +
      ")";
  if (!std::isfinite(s.number("diffusivity"))) {
    if (fit_until <= c.analysis.fit_from)
      out.push_back("diffusivity is null: " + fit_range + "; raise run.measure_strain above " +
                    shown(5.0 * c.analysis.fit_from) + " or lower analysis.fit_from");
    else
      out.push_back("diffusivity is null: fewer than two MSD lags lie in its fit range (" +
                    fit_range + "); lengthen run.measure_strain");
  } else if (!std::isfinite(s.number("diffusivity_err"))) {
    out.push_back("diffusivity_err is null: a block of the window had no lag in the fit range (" +
                  fit_range + "); lengthen run.measure_strain");
  }
}

void vortex_warnings(const io::SummaryJson& s, const SceneConfig& c,
                     std::vector<std::string>& out) {
  if (!c.analysis.vortices || !s.contains("vortex_snapshots")) return;
  const double snapshots = s.number("vortex_snapshots");
  if (snapshots < static_cast<double>(c.analysis.snapshots))
    out.push_back(
        "the vortex statistics used " + shown(snapshots) +
        " snapshots, fewer than analysis.snapshots = " + std::to_string(c.analysis.snapshots) +
        " (the window has fewer steps than snapshots; lengthen run.measure_strain)");
  if (!std::isfinite(s.number("vortex_size")))
    out.push_back(
        "vortex_size is null: no pair of grains shared a vortex in any snapshot "
        "(vortex_count = " +
        shown(s.number("vortex_count")) +
        "); at high I jammed triplets are rare: more analysis.snapshots or a longer "
        "window");
  else if (!std::isfinite(s.number("vortex_size_err")))
    out.push_back(
        "vortex_size_err is null: fewer than two blocks of snapshots gave a size; raise "
        "analysis.snapshots or run.measure_strain");
}

}  // namespace

std::vector<std::string> run_warnings(const io::SummaryJson& summary, const SceneConfig& config,
                                      TargetTolerance tolerance) {
  std::vector<std::string> out;
  steady_warnings(summary, config, out);
  target_warnings(summary, config, tolerance, out);
  msd_warnings(summary, config, out);
  vortex_warnings(summary, config, out);
  return out;
}

std::string result_block(const io::SummaryJson& summary, const std::filesystem::path& out_dir) {
  const auto line = [&](const char* label, const char* key, const char* unit) {
    if (!summary.contains(key)) return std::string();
    const std::string err = std::string(key) + "_err";
    return "  " + std::string(label) + " " +
           with_error(summary.number(key), summary.number(err.c_str())) + unit + "\n";
  };
  std::string b = "result: " + out_dir.string() + "\n";
  b += line("I (measured)     ", "inertial_number", "");
  b += line("sigma_yy / P     ", "pressure_ratio", "");
  b += line("mu_eff           ", "effective_friction", "");
  b += line("phi              ", "packing_fraction", "");
  b += line("D / (d^2 gd)     ", "diffusivity_over_d2_gammadot", "");
  b += line("vortex size l    ", "vortex_size", " d");
  const std::string end = text(summary, "steady_end");
  b += "  steady state      " + end + " at strain " + shown(summary.number("strain_steady")) +
       ", then " + shown(summary.number("strain_measured")) + " strains measured\n";
  return b;
}

}  // namespace shearcell
