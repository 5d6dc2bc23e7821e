// The scene config: defaults, every kind of bad input (each message names the key and the value),
// --set overrides, the exact round trip through to_toml(), the shipped configs and the fuzz corpus.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "src/config/config_loader.h"
#include "src/config/config_schema.h"
#include "src/core/errors.h"

namespace shearcell {
namespace {

namespace fs = std::filesystem;

// ---- Helpers ------------------------------------------------------------------------------------

bool same(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool same(const std::optional<double>& a, const std::optional<double>& b) {
  return a.has_value() == b.has_value() && (!a || same(*a, *b));
}
template <class T>
bool same(const T& a, const T& b) {
  return a == b;
}

// Written out field by field, independently of the schema table, so a field the table forgets
// shows up here. Update it (and kKeyCount) together with scene_config.h.
constexpr std::size_t kKeyCount = 45;
#define EXPECT_SAME_FIELD(field) EXPECT_TRUE(same(a.field, b.field)) << #field
void expect_identical(const SceneConfig& a, const SceneConfig& b) {
  EXPECT_SAME_FIELD(grains.diameter);
  EXPECT_SAME_FIELD(grains.polydispersity);
  EXPECT_SAME_FIELD(grains.density);
  EXPECT_SAME_FIELD(grains.count);
  EXPECT_SAME_FIELD(contact.stiffness);
  EXPECT_SAME_FIELD(contact.restitution);
  EXPECT_SAME_FIELD(contact.friction);
  EXPECT_SAME_FIELD(contact.tangential_stiffness);
  // With a grain count the height is not used, and config.toml records none.
  if (!a.grains.count || !b.grains.count) {
    EXPECT_SAME_FIELD(cell.height);
  }
  EXPECT_SAME_FIELD(cell.aspect);
  EXPECT_SAME_FIELD(flow.inertial_number);
  EXPECT_SAME_FIELD(flow.pressure);
  EXPECT_SAME_FIELD(flow.pressure_control);
  EXPECT_SAME_FIELD(flow.packing_fraction);
  EXPECT_SAME_FIELD(flow.shear_rate);
  EXPECT_SAME_FIELD(flow.servo_gain);
  EXPECT_SAME_FIELD(flow.servo_filter);
  EXPECT_SAME_FIELD(run.steady_strain);
  EXPECT_SAME_FIELD(run.steady_strain_max);
  EXPECT_SAME_FIELD(run.measure_strain);
  EXPECT_SAME_FIELD(run.timestep);
  EXPECT_SAME_FIELD(run.seed);
  EXPECT_SAME_FIELD(run.threads);
  EXPECT_SAME_FIELD(run.precision);
  EXPECT_SAME_FIELD(neighbor.skin);
  EXPECT_SAME_FIELD(neighbor.sort_interval);
  EXPECT_SAME_FIELD(output.frame_interval);
  EXPECT_SAME_FIELD(output.checkpoint_minutes);
  EXPECT_SAME_FIELD(output.observable_interval);
  EXPECT_SAME_FIELD(analysis.msd);
  EXPECT_SAME_FIELD(analysis.vortices);
  EXPECT_SAME_FIELD(analysis.snapshots);
  EXPECT_SAME_FIELD(analysis.fit_from);
  EXPECT_SAME_FIELD(analysis.bin_width);
  EXPECT_SAME_FIELD(analysis.self_pairs);
  EXPECT_SAME_FIELD(analysis.jamming_threshold);
  EXPECT_SAME_FIELD(analysis.pair_weight);
  EXPECT_SAME_FIELD(analysis.pair_distance);
  EXPECT_SAME_FIELD(analysis.exact_pairs_within);
  EXPECT_SAME_FIELD(analysis.near_pair_interval);
  EXPECT_SAME_FIELD(analysis.far_pairs);
  EXPECT_SAME_FIELD(analysis.reference_pairs);
  EXPECT_SAME_FIELD(analysis.tracking);
  EXPECT_SAME_FIELD(analysis.track_interval);
  EXPECT_SAME_FIELD(analysis.track_overlap);
}
#undef EXPECT_SAME_FIELD

/// The InputError message parse_config gives, or a test failure when it accepts the input. Every
/// message is checked to be one line starting "config error: ".
std::string error_of(const std::string& toml_text, const std::vector<std::string>& overrides = {}) {
  try {
    parse_config(toml_text, "scene.toml", overrides);
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind("config error: ", 0), 0u) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    return message;
  }
  ADD_FAILURE() << "accepted: " << toml_text;
  return {};
}

std::string error_of_override(const std::string& override_text) {
  return error_of("", {override_text});
}

std::string read_file(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
}

/// Whether `text` contains `part`, reporting both when it does not.
::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\n  message: " << text << "\n  lacks:   " << part;
}

// ---- Defaults -----------------------------------------------------------------------------------

TEST(Config, DefaultsEmptyTextGivesTheDefaults) {
  ASSERT_NO_FATAL_FAILURE(expect_identical(parse_config("", "empty.toml"), SceneConfig{}));
  ASSERT_NO_FATAL_FAILURE(expect_identical(
      parse_config("# only a comment\n\n[contact]\n", "sparse.toml"), SceneConfig{}));
}

TEST(Config, DefaultsDefaultsAreTheDocumentedOnes) {
  const SceneConfig config = parse_config("", "empty.toml");
  EXPECT_EQ(config.grains.diameter, 1.0);
  EXPECT_EQ(config.grains.polydispersity, 0.2);
  EXPECT_FALSE(config.grains.count.has_value());
  EXPECT_EQ(config.contact.stiffness, 1000.0);
  EXPECT_EQ(config.contact.friction, 0.5);
  EXPECT_EQ(config.cell.height, 20.0);
  EXPECT_EQ(config.flow.inertial_number, 0.1);
  EXPECT_TRUE(config.flow.pressure_control);
  EXPECT_FALSE(config.flow.packing_fraction.has_value());
  EXPECT_FALSE(config.run.steady_strain.has_value());  // "auto"
  EXPECT_EQ(config.run.measure_strain, 25.0);
  EXPECT_EQ(config.run.precision, "double");
  EXPECT_FALSE(config.output.frame_interval.has_value());
  EXPECT_EQ(config.output.checkpoint_minutes, 10.0);
  EXPECT_EQ(config.analysis.snapshots, 100);
}

TEST(Config, SchemaOneRowPerField) {
  EXPECT_EQ(config_schema::keys().size(), kKeyCount);
  std::set<std::string_view> names;
  for (const auto& spec : config_schema::keys()) {
    EXPECT_TRUE(names.insert(spec.name).second) << spec.name;
    EXPECT_FALSE(spec.description.empty()) << spec.name;
  }
}

// ---- Values: ranges, types, finiteness ----------------------------------------------------------

TEST(Config, RangeRealOutOfRangeNamesKeyValueAndBounds) {
  EXPECT_EQ(error_of("[contact]\nrestitution = 1.5\n"),
            "config error: contact.restitution = 1.5 is out of range: allowed 0 < e <= 1 "
            "(scene.toml, line 2)");
  EXPECT_TRUE(contains(error_of("[contact]\nrestitution = 0.0\n"),
                       "contact.restitution = 0.0 is out of range: allowed 0 < e <= 1"));
  EXPECT_TRUE(contains(error_of("[grains]\npolydispersity = 0.51\n"),
                       "grains.polydispersity = 0.51 is out of range: allowed 0 <= p <= 0.5"));
  EXPECT_TRUE(contains(error_of("[contact]\nstiffness = 2e7\n"),
                       "contact.stiffness = 2e7 is out of range: allowed 10 <= k_n/P <= 1e7"));
  EXPECT_TRUE(contains(error_of("[grains]\ndiameter = -1\n"),
                       "grains.diameter = -1 is out of range: allowed d > 0"));
  EXPECT_TRUE(contains(error_of("[run]\nmeasure_strain = 0\n"),
                       "run.measure_strain = 0 is out of range: allowed 0 < strain <= 1e7"));
}

TEST(Config, RangeHardButAllowedEdgesAreAccepted) {
  EXPECT_EQ(parse_config("[grains]\npolydispersity = 0.5\n", "t").grains.polydispersity, 0.5);
  EXPECT_EQ(parse_config("[contact]\nrestitution = 1\n", "t").contact.restitution, 1.0);
  EXPECT_EQ(parse_config("[output]\ncheckpoint_minutes = 0.05\n", "t").output.checkpoint_minutes,
            0.05);
  EXPECT_EQ(parse_config("[output]\nframe_interval = 0\n", "t").output.frame_interval, 0.0);
}

TEST(Config, RangeIntegerOutOfRange) {
  EXPECT_TRUE(contains(error_of("[grains]\ncount = 1\n"),
                       "grains.count = 1 is out of range: allowed 2 <= N <= 10000000"));
  EXPECT_TRUE(contains(error_of("[grains]\ncount = 10000001\n"),
                       "grains.count = 10000001 is out of range"));
  EXPECT_TRUE(contains(error_of("[run]\nthreads = 1025\n"),
                       "run.threads = 1025 is out of range: allowed 0 <= threads <= 1024"));
  EXPECT_TRUE(
      contains(error_of("[run]\nseed = -1\n"), "run.seed = -1 is out of range: allowed seed >= 0"));
  EXPECT_TRUE(contains(error_of("[neighbor]\nsort_interval = 0\n"),
                       "neighbor.sort_interval = 0 is out of range"));
  // Past the int64 range: a range error, not an undefined conversion.
  EXPECT_TRUE(contains(error_of("[run]\nseed = 1e19\n"), "run.seed = 1e19 is out of range"));
}

TEST(Config, RangeOptionalAndAutoKeys) {
  EXPECT_TRUE(contains(error_of("[run]\nsteady_strain = -1\n"),
                       "run.steady_strain = -1 is out of range: allowed 0 <= strain <= 1e6, or "
                       "\"auto\""));
  EXPECT_TRUE(contains(error_of("[run]\nsteady_strain = \"automatic\"\n"),
                       "run.steady_strain = \"automatic\": expected a number or \"auto\""));
  EXPECT_TRUE(contains(error_of("[output]\nframe_interval = -0.5\n"),
                       "output.frame_interval = -0.5 is out of range: allowed strain >= 0"));
  EXPECT_TRUE(
      contains(error_of("[flow]\npressure_control = false\npacking_fraction = 0.99\n"
                        "shear_rate = 0.1\n"),
               "flow.packing_fraction = 0.99 is out of range: allowed 0.05 <= phi <= 0.95"));
  EXPECT_EQ(parse_config("[run]\nsteady_strain = 3\n", "t").run.steady_strain, 3.0);
  EXPECT_FALSE(parse_config("[run]\nsteady_strain = \"auto\"\n", "t").run.steady_strain);
}

TEST(Config, RangeChoiceKey) {
  EXPECT_TRUE(
      contains(error_of("[run]\nprecision = \"single\"\n"),
               "run.precision = \"single\" is not allowed: allowed \"double\" or \"mixed\""));
  EXPECT_EQ(parse_config("[run]\nprecision = \"mixed\"\n", "t").run.precision, "mixed");
}

// Every number key, just past each of its bounds: refused, naming the key and the value; at an
// inclusive bound: accepted.
TEST(Config, RangeEveryNumberKeyRefusesValuesPastItsBounds) {
  // The constant-volume keys are only accepted with pressure control off.
  const std::vector<std::string> constant_volume = {
      "flow.pressure_control=false", "flow.packing_fraction=0.5", "flow.shear_rate=1"};
  for (const auto& spec : config_schema::keys()) {
    if (std::holds_alternative<bool& (*)(SceneConfig&)>(spec.field) || !spec.choices.empty()) {
      continue;
    }
    const bool integer =
        std::holds_alternative<std::int64_t& (*)(SceneConfig&)>(spec.field) ||
        std::holds_alternative<std::optional<std::int64_t>& (*)(SceneConfig&)>(spec.field);
    auto text_of = [integer](double value) {
      return integer ? std::to_string(static_cast<std::int64_t>(value))
                     : config_schema::format_real(value, true);
    };
    const std::string name(spec.name);
    struct Bound {
      double value;
      bool exclusive;
      double outward;
    };
    for (const Bound bound : {Bound{spec.range.min, spec.range.min_exclusive, -1.0},
                              Bound{spec.range.max, spec.range.max_exclusive, +1.0}}) {
      if (!std::isfinite(bound.value)) continue;
      const double step = integer ? 1.0 : std::max(1.0, std::abs(bound.value));
      const double refused = bound.exclusive ? bound.value : bound.value + bound.outward * step;
      const std::string refused_text = text_of(refused);
      EXPECT_TRUE(contains(error_of_override(name + "=" + refused_text),
                           name + " = " + refused_text + " is out of range: allowed "))
          << name;
      if (!bound.exclusive) {
        std::vector<std::string> overrides = constant_volume;
        overrides.push_back(name + "=" + text_of(bound.value));
        EXPECT_NO_THROW(parse_config("", "bounds", overrides)) << name << " = " << bound.value;
      }
    }
  }
}

TEST(Config, TypeWrongTypesNameTheExpectedType) {
  EXPECT_EQ(error_of("[cell]\nheight = \"tall\"\n"),
            "config error: cell.height = \"tall\": expected a number (scene.toml, line 2)");
  EXPECT_TRUE(
      contains(error_of("[cell]\nheight = true\n"), "cell.height = true: expected a number"));
  EXPECT_TRUE(contains(error_of("[cell]\nheight = [20, 30]\n"),
                       "cell.height = [20, 30]: expected a number"));
  EXPECT_TRUE(contains(error_of("[cell]\nheight = 2024-01-01\n"),
                       "cell.height = 2024-01-01: expected a number"));
  EXPECT_TRUE(contains(error_of("[grains]\ncount = \"many\"\n"),
                       "grains.count = \"many\": expected an integer"));
  EXPECT_TRUE(
      contains(error_of("[analysis]\nmsd = 1\n"), "analysis.msd = 1: expected true or false"));
  EXPECT_TRUE(contains(error_of("[run]\nprecision = 2\n"),
                       "run.precision = 2: expected a string: \"double\" or \"mixed\""));
  EXPECT_TRUE(contains(error_of("contact = 3\n"), "contact = 3: expected a section [contact]"));
  EXPECT_TRUE(contains(error_of("[contact.friction]\nx = 1\n"),
                       "contact.friction = {...}: expected a number"));
}

TEST(Config, TypeIntegersServeAsRealsAndWholeRealsAsIntegers) {
  EXPECT_EQ(parse_config("[cell]\nheight = 30\n", "t").cell.height, 30.0);
  EXPECT_EQ(parse_config("[grains]\ncount = 1e4\n", "t").grains.count, 10000);
  EXPECT_EQ(parse_config("[grains]\ncount = 14641.0\n", "t").grains.count, 14641);
  EXPECT_TRUE(
      contains(error_of("[grains]\ncount = 100.5\n"), "grains.count = 100.5: expected an integer"));
  EXPECT_TRUE(contains(error_of("[analysis]\nsnapshots = 2.5\n"),
                       "analysis.snapshots = 2.5: expected an integer"));
}

TEST(Config, TypeNonFiniteNumbersAreRefused) {
  EXPECT_EQ(error_of("[cell]\nheight = nan\n"),
            "config error: cell.height = nan is not a finite number: allowed 3 <= H/d <= 1e5 "
            "(scene.toml, line 2)");
  EXPECT_TRUE(
      contains(error_of("[flow]\npressure = inf\n"), "flow.pressure = inf is not a finite number"));
  EXPECT_TRUE(contains(error_of("[output]\nframe_interval = +inf\n"),
                       "output.frame_interval = inf is not a finite number"));
  EXPECT_TRUE(
      contains(error_of("[grains]\ncount = -inf\n"), "grains.count = -inf is not a finite number"));
  EXPECT_TRUE(contains(error_of_override("contact.friction=nan"),
                       "contact.friction = nan is not a finite number"));
}

TEST(Config, TypeNegativeZeroIsStoredAsZero) {
  const SceneConfig config = parse_config("[contact]\nfriction = -0.0\n", "t");
  EXPECT_EQ(config.contact.friction, 0.0);
  EXPECT_FALSE(std::signbit(config.contact.friction));
}

// ---- Unknown names and syntax -------------------------------------------------------------------

TEST(Config, NamesUnknownKeyGetsTheNearestName) {
  EXPECT_EQ(error_of("[contact]\nfrictoin = 0.3\n"),
            "config error: unknown key 'contact.frictoin' (did you mean 'contact.friction'?) "
            "(scene.toml, line 2)");
  EXPECT_TRUE(contains(error_of("[grains]\nfriction = 0.3\n"),
                       "unknown key 'grains.friction' (did you mean 'contact.friction'?)"));
  EXPECT_TRUE(contains(error_of("inertial_number = 0.3\n"),
                       "unknown key 'inertial_number' (did you mean 'flow.inertial_number'?)"));
  EXPECT_TRUE(
      contains(error_of("[run]\nmeasure_strian = 3\n"), "(did you mean 'run.measure_strain'?)"));
  // Nothing near: the keys of the section are listed instead.
  EXPECT_TRUE(contains(error_of("[cell]\nwidth_of_everything = 3\n"),
                       "unknown key 'cell.width_of_everything' (keys of [cell]: height, aspect)"));
}

TEST(Config, NamesFirstUnknownKeyInReadingOrderIsReported) {
  EXPECT_TRUE(contains(error_of("[run]\nzzz = 1\n[analysis]\naaa = 2\n"), "'run.zzz'"));
}

TEST(Config, NamesUnknownSection) {
  EXPECT_TRUE(contains(error_of("[contcat]\nfriction = 0.3\n"),
                       "unknown section [contcat] (did you mean [contact]?) (scene.toml, line 1)"));
  EXPECT_TRUE(contains(error_of("[neighbour]\nskin = 0.3\n"),
                       "unknown section [neighbour] (did you mean [neighbor]?)"));
  EXPECT_TRUE(contains(error_of("[physics]\ng = 9.8\n"),
                       "unknown section [physics] (sections: grains, contact, cell, flow, run, "
                       "neighbor, output, analysis)"));
}

TEST(Config, SyntaxSyntaxErrorsGiveLineAndColumn) {
  const std::string message = error_of("[cell]\nheight = = 3\n");
  EXPECT_TRUE(contains(message, "config error: scene.toml:2:"));
  EXPECT_TRUE(contains(message, "TOML syntax error"));
  EXPECT_TRUE(contains(error_of("[cell\nheight = 3\n"), "scene.toml:1:"));
  EXPECT_TRUE(contains(error_of("[cell]\nheight = 3\nheight = 4\n"), "scene.toml:3:"));
  EXPECT_TRUE(contains(error_of(std::string("[cell]\nheight = \"\xff\"\n")), "scene.toml:2:"));
}

// toml++ 3.3 has undefined behaviour when it classifies some non-ASCII codepoints (Greek,
// Cyrillic, CJK punctuation) as whitespace or not; the loader shields it, and messages still show
// what the user wrote, at the right column.
TEST(Config, SyntaxNonAsciiTextIsHandledAndShownAsWritten) {
  const std::string after_value = error_of("[contact]\nfriction = 0.5\xce\xbc\n");  // 0.5μ
  EXPECT_TRUE(contains(after_value, "scene.toml:2:"));
  EXPECT_TRUE(contains(after_value, "TOML syntax error"));
  EXPECT_TRUE(contains(after_value, "\xce\xbc")) << "the parser's message shows the μ";
  EXPECT_TRUE(contains(error_of("[run]\nprecision = \"\xce\xbc\"\n"),
                       "run.precision = \"\xce\xbc\" is not allowed"));
  // A line-ending backslash in a multi-line string, then U+00A7 (marzer/tomlplusplus#190).
  EXPECT_TRUE(contains(error_of("[run]\nprecision = \"\"\"\\\n\xc2\xa7\"\"\"\n"),
                       "run.precision = \"\xc2\xa7\" is not allowed"));
  EXPECT_TRUE(contains(error_of("[contact]\n\"\xd0\x96\xe3\x80\x81\" = 1\n"),
                       "unknown key 'contact.\xd0\x96\xe3\x80\x81'"));
  EXPECT_TRUE(contains(error_of_override("run.precision=\xce\xbc"),
                       "run.precision = \"\xce\xbc\" is not allowed"));
  // Comments may hold any text.
  EXPECT_EQ(
      parse_config(
          "# \xce\xbc = 0.5, \xe3\x80\x81\xef\xbc\x8c\n[contact] # \xce\xbc\nfriction = 0.25\n",
          "t")
          .contact.friction,
      0.25);
}

// ---- --set overrides ----------------------------------------------------------------------------

TEST(Config, OverridesValuesOfEveryKind) {
  const SceneConfig config =
      parse_config("[contact]\nfriction = 0.5\n", "t",
                   {"contact.friction=0.25", "analysis.msd=false", "run.precision=mixed",
                    "run.steady_strain=auto", "grains.count=500", " cell.height = 40 ",
                    "output.frame_interval=1"});
  EXPECT_EQ(config.contact.friction, 0.25);  // the override wins over the file
  EXPECT_FALSE(config.analysis.msd);
  EXPECT_EQ(config.run.precision, "mixed");
  EXPECT_FALSE(config.run.steady_strain);
  EXPECT_EQ(config.grains.count, 500);
  EXPECT_EQ(config.cell.height, 40.0);
  EXPECT_EQ(config.output.frame_interval, 1.0);

  EXPECT_EQ(parse_config("", "t", {"run.precision=\"mixed\""}).run.precision, "mixed");
  EXPECT_EQ(parse_config("[run]\nsteady_strain = \"auto\"\n", "t", {"run.steady_strain=2"})
                .run.steady_strain,
            2.0);
  EXPECT_EQ(parse_config("", "t", {"contact.friction=1", "contact.friction=2"}).contact.friction,
            2.0);  // the last one wins
}

TEST(Config, OverridesBadValuesAreCheckedLikeTheFile) {
  EXPECT_EQ(
      error_of_override("contact.friction=11"),
      "config error: contact.friction = 11 is out of range: allowed 0 <= mu <= 10 (from --set)");
  EXPECT_TRUE(contains(error_of_override("analysis.msd=yes"),
                       "analysis.msd = \"yes\": expected true or false"));
  EXPECT_TRUE(contains(error_of_override("cell.height="), "cell.height = \"\": expected a number"));
  EXPECT_TRUE(contains(error_of_override("run.steady_strain=automatic"),
                       "run.steady_strain = \"automatic\": expected a number or \"auto\""));
  // A value that is TOML only together with further lines is text, not a way to add keys.
  EXPECT_TRUE(contains(error_of_override("cell.height=30\n[contact]\nfriction=3"),
                       "cell.height = \"30\\n[contact]\\nfriction=3\": expected a number"));
}

TEST(Config, OverridesMalformedOverrides) {
  EXPECT_EQ(error_of_override("contact.friction"),
            "config error: --set 'contact.friction' has no '=': expected SECTION.KEY=VALUE, e.g. "
            "--set contact.friction=0.3");
  EXPECT_TRUE(contains(error_of_override("nosection=1"),
                       "--set 'nosection=1': the key 'nosection' has no section"));
  EXPECT_TRUE(contains(error_of_override("friction=0.1"), "(did you mean 'contact.friction'?)"));
  EXPECT_TRUE(
      contains(error_of_override(".friction=0.1"), "the key '.friction' is not SECTION.KEY"));
  EXPECT_TRUE(contains(error_of_override("contact.=0.1"), "the key 'contact.' is not SECTION.KEY"));
  EXPECT_TRUE(contains(error_of_override("physics.g=9.8"),
                       "unknown key 'physics.g' (no section [physics]; sections: grains, "));
  EXPECT_TRUE(contains(error_of_override("contact.frictoin=0.1"),
                       "unknown key 'contact.frictoin' (did you mean 'contact.friction'?) "
                       "(from --set)"));
  EXPECT_TRUE(
      contains(error_of_override("contact.friction.x=0.1"), "unknown key 'contact.friction.x'"));
}

// ---- Combinations -------------------------------------------------------------------------------

TEST(Config, CombinationsConstantVolumeNeedsPackingAndShearRate) {
  const std::string both_missing = error_of("[flow]\npressure_control = false\n");
  EXPECT_TRUE(contains(both_missing,
                       "flow.pressure_control = false (constant volume, scene.toml, line 2) needs "
                       "flow.packing_fraction (the packing the grains are compressed to, 0.05 <= "
                       "phi <= 0.95) and flow.shear_rate (the imposed shear rate, 0 <= gamma_dot "
                       "<= 1e9)"));
  EXPECT_TRUE(contains(both_missing, "; flow.packing_fraction and flow.shear_rate are missing"));
  EXPECT_TRUE(contains(error_of("[flow]\npressure_control = false\npacking_fraction = 0.8\n"),
                       "; flow.shear_rate is missing"));
  EXPECT_TRUE(contains(error_of("[flow]\npressure_control = false\nshear_rate = 0.01\n"),
                       "; flow.packing_fraction is missing"));
  EXPECT_TRUE(contains(error_of_override("flow.pressure_control=false"),
                       "flow.pressure_control = false (constant volume, from --set) needs"));

  const SceneConfig config = parse_config(
      "[flow]\npressure_control = false\npacking_fraction = 0.8\nshear_rate = 0.01\n", "t");
  EXPECT_FALSE(config.flow.pressure_control);
  EXPECT_EQ(config.flow.packing_fraction, 0.8);
  EXPECT_EQ(config.flow.shear_rate, 0.01);
}

TEST(Config, CombinationsPressureControlRefusesConstantVolumeKeys) {
  EXPECT_TRUE(contains(error_of("[flow]\npacking_fraction = 0.8\n"),
                       "flow.packing_fraction = 0.8 (scene.toml, line 2) is only for constant "
                       "volume, but flow.pressure_control = true"));
  EXPECT_TRUE(contains(error_of("[flow]\npressure_control = true\nshear_rate = 0.01\n"),
                       "flow.shear_rate = 0.01"));
  EXPECT_TRUE(contains(error_of_override("flow.shear_rate=0.01"), "(from --set)"));
  // An override can switch a constant-volume file back to pressure control only by also removing
  // the constant-volume keys, which --set cannot do: the clash is reported.
  EXPECT_TRUE(contains(error_of("[flow]\npressure_control = false\npacking_fraction = 0.8\n"
                                "shear_rate = 0.01\n",
                                {"flow.pressure_control=true"}),
                       "flow.packing_fraction = 0.8"));
}

// ---- Round trip ---------------------------------------------------------------------------------

SceneConfig every_key_changed() {
  SceneConfig config;
  config.grains = {2.5, 0.35, 2.75, 5000};
  config.contact = {12345.0, 0.875, 0.0, 0.25};
  config.cell = {33.5, 2.25};
  config.flow.inertial_number = 0.0125;
  config.flow.pressure = 7.5;
  config.flow.pressure_control = false;
  config.flow.packing_fraction = 0.81;
  config.flow.shear_rate = 0.03;
  config.flow.servo_gain = 0.004;
  config.flow.servo_filter = 2.5;
  config.run.steady_strain = 3.5;
  config.run.steady_strain_max = 40.0;
  config.run.measure_strain = 12.0;
  config.run.timestep = 0.0255;
  config.run.seed = 9007199254740993;  // not a double: must stay an integer all the way
  config.run.threads = 7;
  config.run.precision = "mixed";
  config.neighbor = {0.45, 25};
  config.output.frame_interval = 0.125;
  config.output.checkpoint_minutes = 0.05;
  config.output.observable_interval = 3.0;
  config.analysis = {false,     false, 250, 0.5,       0.025, false, "touching", "count",
                     "contact", 4.5,   3,   "counted", 2e8,   true,  0.02,       0.3};
  return config;
}

void expect_round_trip(const SceneConfig& config) {
  const std::string text = to_toml(config);
  SceneConfig parsed;
  ASSERT_NO_THROW(parsed = parse_config(text, "to_toml")) << text;
  expect_identical(parsed, config);
  EXPECT_EQ(to_toml(parsed), text);
}

TEST(Config, RoundTripDefaults) {
  ASSERT_NO_FATAL_FAILURE(expect_round_trip(SceneConfig{}));
}

TEST(Config, RoundTripEveryKeyChanged) {
  const SceneConfig changed = every_key_changed();
  ASSERT_NO_FATAL_FAILURE(expect_round_trip(changed));

  // The changed config really changes every key: to_toml() writes the keys in the same order, one
  // line each after its description, so every such line must differ from the defaults' line.
  auto lines_of = [](const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream stream(text);
    for (std::string line; std::getline(stream, line);) lines.push_back(line);
    return lines;
  };
  const std::vector<std::string> changed_lines = lines_of(to_toml(changed));
  const std::vector<std::string> default_lines = lines_of(to_toml(SceneConfig{}));
  ASSERT_EQ(changed_lines.size(), default_lines.size());
  std::size_t key_lines = 0;
  for (std::size_t i = 1; i < changed_lines.size(); ++i) {
    if (changed_lines[i - 1].find(" | allowed ") == std::string::npos) continue;
    ++key_lines;
    EXPECT_NE(changed_lines[i], default_lines[i]);
  }
  EXPECT_EQ(key_lines, kKeyCount);
}

TEST(Config, RoundTripDoublesComeBackBitForBit) {
  SceneConfig config;
  config.grains.diameter = 0.1 + 0.2;  // 0.30000000000000004
  config.grains.density = 1.0 / 3.0;
  config.flow.pressure = std::numeric_limits<double>::denorm_min();
  config.output.checkpoint_minutes = std::numeric_limits<double>::max();
  config.cell.height = std::nextafter(20.0, 21.0);
  config.run.steady_strain = 0.0;
  config.output.frame_interval = 0.0;  // "no frames", written as 0, not left out
  ASSERT_NO_FATAL_FAILURE(expect_round_trip(config));
}

TEST(Config, RoundTripEveryKeyIsWrittenAfterItsDescription) {
  const std::string text = to_toml(SceneConfig{});
  for (const auto& spec : config_schema::keys()) {
    const std::string comment = "# " + std::string(spec.description) + " | allowed ";
    const std::size_t at = text.find(comment);
    ASSERT_NE(at, std::string::npos) << spec.name;
    const std::string next_line = text.substr(text.find('\n', at) + 1);
    EXPECT_TRUE(next_line.rfind(std::string(spec.leaf()) + " = ", 0) == 0 ||
                next_line.rfind("# " + std::string(spec.leaf()) + " is absent", 0) == 0)
        << spec.name;
  }
  EXPECT_TRUE(contains(text, "steady_strain = \"auto\"\n"));
}

// ---- Files --------------------------------------------------------------------------------------

TEST(Config, FilesEveryShippedConfigLoads) {
  const fs::path directory = fs::path(SHEARCELL_SOURCE_DIR) / "configs";
  std::set<std::string> loaded;
  for (const auto& entry : fs::directory_iterator(directory)) {
    if (entry.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(load_config(entry.path())) << entry.path();
    EXPECT_EQ(read_file(entry.path()).rfind("# ", 0), 0u) << entry.path() << ": no header comment";
    loaded.insert(entry.path().filename().string());
  }
  for (const char* expected :
       {"quick.toml", "frictionless.toml", "low_inertia.toml", "collisional.toml", "tall.toml",
        "paper_frictional.toml", "lammps_constant_volume.toml"}) {
    EXPECT_TRUE(loaded.count(expected)) << expected;
  }
}

TEST(Config, FilesShippedScenesHoldWhatTheyPromise) {
  const fs::path directory = fs::path(SHEARCELL_SOURCE_DIR) / "configs";
  const SceneConfig quick = load_config(directory / "quick.toml");
  EXPECT_EQ(quick.cell.height, 20.0);
  EXPECT_EQ(quick.flow.inertial_number, 0.1);
  EXPECT_EQ(quick.contact.friction, 0.5);
  EXPECT_EQ(quick.run.measure_strain, 25.0);
  EXPECT_FALSE(quick.run.steady_strain);
  EXPECT_EQ(quick.output.frame_interval, 0.25);
  EXPECT_EQ(quick.output.checkpoint_minutes, 2.0);

  EXPECT_EQ(load_config(directory / "frictionless.toml").contact.friction, 0.0);
  EXPECT_EQ(load_config(directory / "low_inertia.toml").flow.inertial_number, 1e-3);
  EXPECT_EQ(load_config(directory / "collisional.toml").flow.inertial_number, 0.5);
  EXPECT_EQ(load_config(directory / "tall.toml").cell.height, 120.0);
  const SceneConfig paper = load_config(directory / "paper_frictional.toml");
  EXPECT_EQ(paper.run.measure_strain, 25.0);
  EXPECT_EQ(paper.output.frame_interval, 0.25);

  const SceneConfig lammps = load_config(directory / "lammps_constant_volume.toml");
  EXPECT_EQ(lammps.grains.count, 14641);
  EXPECT_EQ(lammps.grains.polydispersity, 0.2);
  EXPECT_EQ(lammps.contact.stiffness, 1000.0);
  EXPECT_EQ(lammps.contact.tangential_stiffness, 0.5);
  EXPECT_EQ(lammps.contact.restitution, 0.5);
  EXPECT_FALSE(lammps.flow.pressure_control);
  EXPECT_EQ(lammps.flow.packing_fraction, 0.82);
  EXPECT_EQ(lammps.flow.shear_rate, 0.01);
  EXPECT_EQ(lammps.run.timestep, 0.0255);
  EXPECT_EQ(lammps.neighbor.skin, 0.2);
  EXPECT_FALSE(lammps.analysis.msd);
  EXPECT_FALSE(lammps.analysis.vortices);
}

TEST(Config, FilesLoadAppliesOverridesAndNamesTheFile) {
  const fs::path quick = fs::path(SHEARCELL_SOURCE_DIR) / "configs" / "quick.toml";
  EXPECT_EQ(load_config(quick, {"cell.height=30"}).cell.height, 30.0);
  try {
    load_config(quick, {"contact.restitution=2"});
    ADD_FAILURE() << "accepted restitution 2";
  } catch (const InputError& error) {
    EXPECT_TRUE(contains(error.what(), "contact.restitution = 2 is out of range"));
  }
  const fs::path bad = fs::temp_directory_path() / "shearcell_test_config_bad.toml";
  std::ofstream(bad) << "[contact]\nrestitution = 0\n";
  try {
    load_config(bad);
    ADD_FAILURE() << "accepted restitution 0";
  } catch (const InputError& error) {
    EXPECT_TRUE(contains(error.what(), "(" + bad.string() + ", line 2)"));
  }
  fs::remove(bad);
}

TEST(Config, FilesUnreadableFilesAreInputErrors) {
  EXPECT_THROW(load_config("/nonexistent/shearcell/scene.toml"), InputError);
  EXPECT_THROW(load_config(fs::temp_directory_path()), InputError);
  try {
    load_config("/nonexistent/shearcell/scene.toml");
  } catch (const InputError& error) {
    EXPECT_TRUE(contains(error.what(), "/nonexistent/shearcell/scene.toml"));
  }
}

// The fuzz seed corpus, run without libFuzzer, split as fuzz_config.cpp splits it (leading
// "--set ..." lines are overrides): every file parses or throws InputError, nothing else, and
// whatever parses comes back identical through to_toml().
TEST(Config, FuzzCorpusEveryFileReturnsOrThrowsInputError) {
  const fs::path directory = fs::path(SHEARCELL_SOURCE_DIR) / "tests" / "fuzz" / "corpus";
  constexpr std::string_view kOverridePrefix = "--set ";
  std::size_t files = 0;
  std::size_t accepted = 0;
  for (const auto& entry : fs::directory_iterator(directory)) {
    if (!entry.is_regular_file()) continue;
    ++files;
    const std::string contents = read_file(entry.path());
    std::string_view text = contents;
    std::vector<std::string> overrides;
    while (text.substr(0, kOverridePrefix.size()) == kOverridePrefix) {
      const std::size_t line_end = text.find('\n');
      overrides.emplace_back(
          text.substr(kOverridePrefix.size(), line_end - kOverridePrefix.size()));
      text = line_end == std::string_view::npos ? std::string_view{} : text.substr(line_end + 1);
    }
    try {
      const SceneConfig config = parse_config(text, entry.path().filename().string(), overrides);
      ++accepted;
      expect_identical(parse_config(to_toml(config), "to_toml"), config);
    } catch (const InputError&) {
    } catch (const std::exception& error) {
      ADD_FAILURE() << entry.path() << ": not an InputError: " << error.what();
    }
  }
  EXPECT_GE(files, 10u);
  EXPECT_GE(accepted, 5u);
}

}  // namespace
}  // namespace shearcell
