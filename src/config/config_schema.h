#pragma once
// The scene-config schema: one row per key. Validation, the "did you mean" suggestions and
// to_toml() all read this one table, so adding a key is one row in config_schema.cpp (plus its
// field in scene_config.h).
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "src/config/scene_config.h"

namespace shearcell::config_schema {

/// Where a key's value lives in a SceneConfig. The alternative is the key's type: a real, an
/// integer, a bool, a string from a fixed list, or an optional real / integer. Reading the field of
/// a default-constructed SceneConfig gives the key's default, so defaults live only in
/// scene_config.h and cannot drift from this table.
using FieldAccess = std::variant<double& (*)(SceneConfig&), std::int64_t& (*)(SceneConfig&),
                                 bool& (*)(SceneConfig&), std::string& (*)(SceneConfig&),
                                 std::optional<double>& (*)(SceneConfig&),
                                 std::optional<std::int64_t>& (*)(SceneConfig&)>;

/// The allowed interval of a number key; infinite bounds mean "no bound" (values must still be
/// finite). Integer keys use the same doubles: every bound in the table is exactly representable.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;

  bool contains(double value) const;
};

/// One key of the scene config.
struct KeySpec {
  std::string_view name;  ///< full dotted name, "section.key", the same path as in SceneConfig
  FieldAccess field;
  Range range;                 ///< number keys only
  std::string_view symbol;     ///< the quantity's name in range messages, e.g. "e" in "0 < e <= 1"
  std::string_view auto_word;  ///< optional keys: the string that spells "absent" ("auto"); empty
                               ///< when absence is spelled by leaving the key out
  std::vector<std::string_view> choices;  ///< string keys: the allowed values
  std::string_view description;           ///< one line, written as a comment by to_toml()

  std::string_view section() const { return name.substr(0, name.find('.')); }
  std::string_view leaf() const { return name.substr(name.find('.') + 1); }
};

/// Every key, grouped by section in the order to_toml() writes them.
const std::vector<KeySpec>& keys();

/// The section names in first-appearance order of keys().
const std::vector<std::string_view>& sections();

/// "allowed 0 < e <= 1" style text for a number key (without the word "allowed"), including the
/// auto word when the key has one; for string keys the quoted choices joined with "or".
std::string allowed_text(const KeySpec& spec);

/// Shortest text that reads back as exactly this double ("0.1", "1e7", "2.0" when `as_toml_float`
/// so a TOML reader sees a float, "2" otherwise); "nan", "inf", "-inf" for non-finite values.
std::string format_real(double value, bool as_toml_float);

/// A TOML basic string literal for `text`, quotes included, with every control character escaped.
std::string quote_string(std::string_view text);

}  // namespace shearcell::config_schema
