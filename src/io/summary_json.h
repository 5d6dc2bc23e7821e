#pragma once
// summary.json: one flat JSON object of a run's headline numbers (INTERFACE.md), keys in the order
// they were first set so that the file reads like a report. nlohmann::ordered_json writes and
// parses the text; this class keeps the order, the value types and the flat-object check. Doubles
// are printed in round-trip form (parsing the text gives back the same double; Grisu2, so now and
// then one digit longer than the shortest) and whole ones keep a ".0", which tells them from
// integers; NaN and infinities, which JSON cannot express, are written as null. The one nested
// value allowed is a list of strings (the run's `warnings`).
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace shearcell::io {

class SummaryJson {
 public:
  using Value = std::variant<double, std::int64_t, std::string, bool, std::vector<std::string>>;

  /// Setting an existing key replaces its value and keeps its position.
  void set(std::string_view key, double value);
  void set(std::string_view key, std::int64_t value);
  void set(std::string_view key, std::string value);
  void set(std::string_view key, bool value);
  void set(std::string_view key, std::vector<std::string> value);
  // Without these, a string literal would convert to bool and an int would be ambiguous.
  void set(std::string_view key, const char* value) { set(key, std::string(value)); }
  template <std::integral Integer>
  requires(!std::same_as<Integer, bool> &&
           !std::same_as<Integer, std::int64_t>) void set(std::string_view key, Integer value) {
    set(key, static_cast<std::int64_t>(value));
  }

  bool contains(std::string_view key) const;
  /// The value of `key`, or nullptr.
  const Value* find(std::string_view key) const;
  /// The value of `key` as a number (integers and booleans too); NaN when absent, null or not a
  /// number.
  double number(std::string_view key) const;
  const std::vector<std::pair<std::string, Value>>& entries() const { return entries_; }

  /// The object, one key per line, ending in a newline.
  std::string to_string() const;
  /// Writes to_string() through a temporary and a rename. Throws RunError.
  void write_atomically(const std::filesystem::path& path) const;

  /// Parses a flat JSON object (as written by to_string(), or by hand). Integers without fraction
  /// or exponent that fit in int64 become int64, other numbers double, null becomes NaN. Throws
  /// InputError naming the file and what is wrong: a missing file, a syntax error (with its line
  /// and column), a number beyond a double, a top level that is not an object, a nested value other
  /// than a list of strings.
  static SummaryJson read(const std::filesystem::path& path);
  static SummaryJson parse(std::string_view text, std::string_view source_name);
  /// The numeric keys of a flat object (booleans as 0/1, null as NaN); strings and lists are
  /// skipped.
  static std::map<std::string, double> read_numbers(const std::filesystem::path& path);

 private:
  std::vector<std::pair<std::string, Value>> entries_;
};

/// `text` as a JSON string literal, quotes included.
std::string json_quoted(std::string_view text);
/// `value` as a JSON number in shortest round-trip form ("2" for 2.0), or null when not finite.
/// to_string() does not use it: nlohmann formats the doubles there.
std::string json_number(double value);

}  // namespace shearcell::io
