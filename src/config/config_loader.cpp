#include "src/config/config_loader.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>

#include "src/config/config_schema.h"
#include "src/core/errors.h"

namespace shearcell {
namespace {

namespace schema = config_schema;
using schema::KeySpec;

template <class... Visitors>
struct Overloaded : Visitors... {
  using Visitors::operator()...;
};
template <class... Visitors>
Overloaded(Visitors...) -> Overloaded<Visitors...>;  // clang 14 lacks aggregate deduction

[[noreturn]] void fail(const std::string& message) {
  throw InputError("config error: " + message);
}

// ---- Shielding toml++ 3.3 from its whitespace bug -----------------------------------------------

// toml++ 3.3.0 (the Debian package) reaches __builtin_unreachable() in
// is_non_ascii_horizontal_whitespace() for 3019 codepoints (Greek, Cyrillic, CJK punctuation, ...)
// whenever it asks whether one of them is whitespace: right after a value ("0.5μ"), after a
// line-ending backslash in a multi-line string (marzer/tomlplusplus#190, #295). That is undefined
// behaviour on user input, found by the fuzzer. So before parsing, each of those codepoints is
// replaced by a private-use stand-in (U+E000 + its index), which the parser classifies correctly
// and which, like the original, is non-ASCII, not whitespace and not a key character; columns
// count codepoints, so positions in messages are unchanged. Text that comes back out of the
// parser is mapped back before it is shown. No valid config holds non-ASCII text outside comments
// (every key and every allowed string is ASCII), so what is accepted is unchanged too.
struct CodepointRange {
  char32_t first;
  char32_t last;
};
constexpr CodepointRange kCodepointsTomlppMisclassifies[] = {
    {0x00A1, 0x0499}, {0x2C5E, 0x2FFF}, {0x3001, 0x3057}, {0xFB26, 0xFEFE}};
constexpr char32_t kFirstStandIn = 0xE000;  // start of the private use area

std::optional<char32_t> stand_in_for(char32_t codepoint) {
  char32_t offset = 0;
  for (const CodepointRange& range : kCodepointsTomlppMisclassifies) {
    if (codepoint >= range.first && codepoint <= range.last) {
      return kFirstStandIn + offset + (codepoint - range.first);
    }
    offset += range.last - range.first + 1;
  }
  return std::nullopt;
}

std::optional<char32_t> original_of(char32_t stand_in) {
  if (stand_in < kFirstStandIn) return std::nullopt;
  char32_t offset = stand_in - kFirstStandIn;
  for (const CodepointRange& range : kCodepointsTomlppMisclassifies) {
    const char32_t size = range.last - range.first + 1;
    if (offset < size) return range.first + offset;
    offset -= size;
  }
  return std::nullopt;
}

bool is_continuation(unsigned char byte) {
  return (byte & 0xC0) == 0x80;
}

/// The codepoint of the well-formed two- or three-byte UTF-8 sequence at `text[at]` and its
/// length, or length 0. As strict as toml++'s decoder (no overlong forms, no surrogates), so both
/// see the same codepoints up to the first malformed byte, where toml++ stops.
std::pair<char32_t, std::size_t> decode_two_or_three_bytes(std::string_view text, std::size_t at) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[at + i]); };
  const std::size_t left = text.size() - at;
  if (left >= 2 && byte(0) >= 0xC2 && byte(0) <= 0xDF && is_continuation(byte(1))) {
    return {static_cast<char32_t>(((byte(0) & 0x1F) << 6) | (byte(1) & 0x3F)), 2};
  }
  if (left >= 3 && (byte(0) & 0xF0) == 0xE0 && is_continuation(byte(1)) &&
      is_continuation(byte(2)) && !(byte(0) == 0xE0 && byte(1) < 0xA0) &&
      !(byte(0) == 0xED && byte(1) >= 0xA0)) {
    return {static_cast<char32_t>(((byte(0) & 0x0F) << 12) | ((byte(1) & 0x3F) << 6) |
                                  (byte(2) & 0x3F)),
            3};
  }
  return {0, 0};
}

void append_utf8(char32_t codepoint, std::string& out) {  // codepoints below U+10000 only
  if (codepoint < 0x800) {
    out += static_cast<char>(0xC0 | (codepoint >> 6));
  } else {
    out += static_cast<char>(0xE0 | (codepoint >> 12));
    out += static_cast<char>(0x80 | ((codepoint >> 6) & 0x3F));
  }
  out += static_cast<char>(0x80 | (codepoint & 0x3F));
}

/// `text` with every codepoint that `replacement` maps replaced; all other bytes kept as they are.
std::string with_codepoints_replaced(std::string_view text,
                                     std::optional<char32_t> (*replacement)(char32_t)) {
  std::string out;
  out.reserve(text.size() + text.size() / 2);
  for (std::size_t at = 0; at < text.size();) {
    const auto [codepoint, length] = decode_two_or_three_bytes(text, at);
    if (length == 0) {
      out += text[at++];
      continue;
    }
    if (const auto replaced = replacement(codepoint)) {
      append_utf8(*replaced, out);
    } else {
      out.append(text.substr(at, length));
    }
    at += length;
  }
  return out;
}

/// TOML text safe to hand to toml++ 3.3.
std::string shielded(std::string_view toml_text) {
  return with_codepoints_replaced(toml_text, stand_in_for);
}

/// Text that went through the parser (a string, a key, a parser message) as the user wrote it.
std::string as_written(std::string_view parsed_text) {
  return with_codepoints_replaced(parsed_text, original_of);
}

// ---- Showing user text in one-line messages -----------------------------------------------------

// Long or strange input (the fuzzer writes plenty) must not turn a message into pages or into
// several lines, so names and values are cut short and control characters are escaped.
constexpr std::size_t kShownChars = 60;
constexpr std::size_t kShownDescriptionChars = 200;

std::string_view cut(std::string_view text, std::size_t max_chars, bool& was_cut) {
  was_cut = text.size() > max_chars;
  if (!was_cut) return text;
  std::size_t end = max_chars;
  // Do not split a UTF-8 sequence: back off over continuation bytes.
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  return text.substr(0, end);
}

/// User text (a key, a source name, a parser's description) with control characters escaped, cut
/// to max_chars.
std::string printable(std::string_view text, std::size_t max_chars = kShownChars) {
  bool was_cut = false;
  std::string shown;
  for (const char character : cut(text, max_chars, was_cut)) {
    const auto byte = static_cast<unsigned char>(character);
    if (byte >= 0x20 && byte != 0x7f) {
      shown += character;
    } else if (character == '\n') {
      shown += "\\n";
    } else if (character == '\t') {
      shown += "\\t";
    } else {
      constexpr char kHexDigits[] = "0123456789ABCDEF";
      shown += {'\\', 'x', kHexDigits[byte >> 4], kHexDigits[byte & 0xF]};
    }
  }
  return was_cut ? shown + "..." : shown;
}

std::string shown_name(std::string_view name) {
  // Appended piece by piece: "'" + std::string&& trips a false -Wrestrict in GCC 12.
  std::string shown = "'";
  shown += printable(name);
  shown += '\'';
  return shown;
}

std::string shown_scalar(const toml::node& node) {
  if (const auto* text = node.as_string()) {
    bool was_cut = false;
    const std::string written = as_written(text->get());
    const std::string quoted = schema::quote_string(cut(written, kShownChars, was_cut));
    return was_cut ? quoted.substr(0, quoted.size() - 1) + "...\"" : quoted;
  }
  if (const auto* number = node.as_integer()) return std::to_string(number->get());
  if (const auto* number = node.as_floating_point())
    return schema::format_real(number->get(), true);
  if (const auto* flag = node.as_boolean()) return flag->get() ? "true" : "false";
  if (node.is_array()) return "[...]";
  if (node.is_table()) return "{...}";
  std::ostringstream stream;  // dates and times
  node.visit([&stream](const auto& value) { stream << value; });
  return printable(stream.str());
}

/// A value as the user wrote it, near enough: arrays show their first few elements.
std::string shown_value(const toml::node& node) {
  const auto* array = node.as_array();
  if (array == nullptr) return shown_scalar(node);
  constexpr std::size_t kShownElements = 4;
  std::string text = "[";
  for (std::size_t i = 0; i < array->size() && i < kShownElements; ++i) {
    if (i > 0) text += ", ";
    text += shown_scalar(*array->get(i));
  }
  if (array->size() > kShownElements) text += ", ...";
  return text + "]";
}

// ---- Suggestions --------------------------------------------------------------------------------

constexpr std::size_t kLongestNameToSuggestFor = 100;

char lower(char c) {
  return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
}

/// Optimal-string-alignment distance, case-insensitive: a swap of two neighbouring letters
/// ("frictoin") counts as one edit, the most common typo.
std::size_t edit_distance(std::string_view from, std::string_view to) {
  const std::size_t columns = to.size() + 1;
  std::vector<std::size_t> before_previous(columns), previous(columns), current(columns);
  for (std::size_t j = 0; j < columns; ++j) previous[j] = j;
  for (std::size_t i = 1; i <= from.size(); ++i) {
    current[0] = i;
    for (std::size_t j = 1; j < columns; ++j) {
      const std::size_t substitution = lower(from[i - 1]) == lower(to[j - 1]) ? 0 : 1;
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + substitution});
      if (i > 1 && j > 1 && lower(from[i - 1]) == lower(to[j - 2]) &&
          lower(from[i - 2]) == lower(to[j - 1])) {
        current[j] = std::min(current[j], before_previous[j - 2] + 1);
      }
    }
    std::swap(before_previous, previous);
    std::swap(previous, current);
  }
  return previous[to.size()];
}

std::size_t tolerated_edits(std::string_view name) {
  return std::max<std::size_t>(2, name.size() / 3);
}

/// The valid key nearest to `unknown` over the full dotted names; a key put in the wrong section
/// ("grains.friction", or "friction" at the top level) is one edit from the right one.
const KeySpec* nearest_key(std::string_view unknown) {
  if (unknown.size() > kLongestNameToSuggestFor) return nullptr;
  const std::size_t dot = unknown.find('.');
  const std::string_view leaf = dot == std::string_view::npos ? unknown : unknown.substr(dot + 1);
  const KeySpec* best = nullptr;
  std::size_t best_distance = tolerated_edits(leaf) + 1;
  for (const KeySpec& spec : schema::keys()) {
    const std::size_t distance =
        std::min(edit_distance(unknown, spec.name), edit_distance(leaf, spec.leaf()) + 1);
    if (distance < best_distance) {
      best = &spec;
      best_distance = distance;
    }
  }
  return best;
}

std::optional<std::string_view> nearest_section(std::string_view unknown) {
  if (unknown.size() > kLongestNameToSuggestFor) return std::nullopt;
  std::optional<std::string_view> best;
  std::size_t best_distance = tolerated_edits(unknown) + 1;
  for (const std::string_view section : schema::sections()) {
    const std::size_t distance = edit_distance(unknown, section);
    if (distance < best_distance) {
      best = section;
      best_distance = distance;
    }
  }
  return best;
}

bool is_section(std::string_view name) {
  const auto& sections = schema::sections();
  return std::find(sections.begin(), sections.end(), name) != sections.end();
}

std::string joined_sections() {
  std::string text;
  for (const std::string_view section : schema::sections()) {
    text += (text.empty() ? "" : ", ") + std::string(section);
  }
  return text;
}

std::string keys_of_section(std::string_view section) {
  std::string text;
  for (const KeySpec& spec : schema::keys()) {
    if (spec.section() == section) text += (text.empty() ? "" : ", ") + std::string(spec.leaf());
  }
  return text;
}

/// "unknown key 'x' (did you mean 'y'?)", or, with nothing near, the keys that exist.
std::string unknown_key_message(std::string_view full_name) {
  std::string message = "unknown key " + shown_name(full_name);
  if (const KeySpec* nearest = nearest_key(full_name)) {
    return message + " (did you mean '" + std::string(nearest->name) + "'?)";
  }
  const std::size_t dot = full_name.find('.');
  if (dot == std::string_view::npos) {
    return message + " (every key belongs to a section: " + joined_sections() + ")";
  }
  const std::string_view section = full_name.substr(0, dot);
  if (!is_section(section)) {  // possible from --set
    return message + " (no section [" + printable(section) + "]; sections: " + joined_sections() +
           ")";
  }
  return message + " (keys of [" + std::string(section) + "]: " + keys_of_section(section) + ")";
}

std::string unknown_section_message(std::string_view name) {
  std::string message = "unknown section [" + printable(name) + "]";
  if (const auto nearest = nearest_section(name)) {
    return message + " (did you mean [" + std::string(*nearest) + "]?)";
  }
  if (const KeySpec* nearest = nearest_key(name)) {  // a key written as a section
    return message + " (did you mean the key '" + std::string(nearest->name) + "'?)";
  }
  return message + " (sections: " + joined_sections() + ")";
}

// ---- Gathering the values -----------------------------------------------------------------------

/// A value for one schema key, and where it came from (for messages).
struct FoundValue {
  const toml::node* node = nullptr;
  std::string origin;  ///< "scene.toml, line 4" or "from --set"
};

std::string origin_in_file(std::string_view source_name, const toml::source_region& region) {
  std::string origin = printable(source_name);
  if (region.begin.line > 0) origin += ", line " + std::to_string(region.begin.line);
  return origin;
}

std::optional<std::size_t> key_index(std::string_view full_name) {
  const auto& keys = schema::keys();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (keys[i].name == full_name) return i;
  }
  return std::nullopt;
}

/// The first problem of a file in reading order; its message is built only once it is chosen, as
/// a suggestion costs an edit distance to every key and a fuzzed file may hold thousands.
struct StructureProblem {
  enum class Kind { kUnknownKey, kUnknownSection, kSectionNotTable } kind;
  toml::source_position position;
  std::string name;
  const toml::node* node;
};

bool comes_before(const toml::source_position& a, const toml::source_position& b) {
  return a.line != b.line ? a.line < b.line : a.column < b.column;
}

/// Fills `found` from the file's table; throws on the first unknown key or section.
void gather_file_values(const toml::table& root, std::string_view source_name,
                        std::vector<FoundValue>& found) {
  std::optional<StructureProblem> first_problem;
  auto note_problem = [&first_problem](StructureProblem problem) {
    if (!first_problem || comes_before(problem.position, first_problem->position)) {
      first_problem = std::move(problem);
    }
  };
  for (const auto& [section_key, section_node] : root) {
    const std::string_view section = section_key.str();
    if (!is_section(section)) {
      const auto kind = section_node.is_table() ? StructureProblem::Kind::kUnknownSection
                                                : StructureProblem::Kind::kUnknownKey;
      note_problem({kind, section_key.source().begin, as_written(section), &section_node});
      continue;
    }
    const toml::table* section_table = section_node.as_table();
    if (section_table == nullptr) {
      note_problem({StructureProblem::Kind::kSectionNotTable, section_key.source().begin,
                    std::string(section), &section_node});
      continue;
    }
    for (const auto& [key, node] : *section_table) {
      std::string full_name =
          std::string(section) + "." + std::string(key.str());  // ASCII if known
      if (const auto index = key_index(full_name)) {
        found[*index] = {&node, origin_in_file(source_name, node.source())};
      } else {
        note_problem({StructureProblem::Kind::kUnknownKey, key.source().begin,
                      as_written(full_name), &node});
      }
    }
  }
  if (!first_problem) return;

  std::string message;
  switch (first_problem->kind) {
    case StructureProblem::Kind::kUnknownKey:
      message = unknown_key_message(first_problem->name);
      break;
    case StructureProblem::Kind::kUnknownSection:
      message = unknown_section_message(first_problem->name);
      break;
    case StructureProblem::Kind::kSectionNotTable:
      message = first_problem->name + " = " + shown_value(*first_problem->node) +
                ": expected a section [" + first_problem->name + "] of keys";
      break;
  }
  toml::source_region region;
  region.begin = first_problem->position;
  fail(message + " (" + origin_in_file(source_name, region) + ")");
}

std::string_view trimmed(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

/// Applies "section.key=value" overrides on top of `found`. The parsed values are kept in
/// `storage`, which must outlive `found` (a deque never moves what it holds).
void gather_overrides(const std::vector<std::string>& overrides, std::deque<toml::table>& storage,
                      std::vector<FoundValue>& found) {
  constexpr std::string_view kForm = "expected SECTION.KEY=VALUE, e.g. --set contact.friction=0.3";
  for (const std::string& override_text : overrides) {
    const std::size_t equals = override_text.find('=');
    if (equals == std::string::npos) {
      fail("--set " + shown_name(override_text) + " has no '=': " + std::string(kForm));
    }
    const std::string_view key = trimmed(std::string_view(override_text).substr(0, equals));
    const std::string_view value_text = trimmed(std::string_view(override_text).substr(equals + 1));
    const std::size_t dot = key.find('.');
    if (dot == std::string_view::npos || dot == 0 || dot + 1 == key.size()) {
      std::string message =
          "--set " + shown_name(override_text) + ": the key " + shown_name(key) +
          (dot == std::string_view::npos ? " has no section" : " is not SECTION.KEY");
      if (const KeySpec* nearest = nearest_key(key)) {
        message += " (did you mean '" + std::string(nearest->name) + "'?)";
      }
      fail(message + "; " + std::string(kForm));
    }
    const auto index = key_index(key);
    if (!index) fail(unknown_key_message(key) + " (from --set)");

    // The value is TOML when it parses as one ("0.3", "true", "\"mixed\""), and otherwise the bare
    // text, so `--set run.steady_strain=auto` needs no shell-escaped quotes. A value that parses
    // only together with extra lines ("1\n[x]") is taken as text too.
    toml::table& holder = storage.emplace_back();
    bool parsed_as_toml = false;
    const std::string document = "value = " + shielded(value_text);
    constexpr std::string_view kSourceName = "--set";
#if TOML_EXCEPTIONS
    try {
      holder = toml::parse(document, kSourceName);
      parsed_as_toml = holder.size() == 1 && holder.contains("value");
    } catch (const toml::parse_error&) {
    }
#else
    if (auto result = toml::parse(document, kSourceName)) {
      holder = std::move(result).table();
      parsed_as_toml = holder.size() == 1 && holder.contains("value");
    }
#endif
    if (!parsed_as_toml) {
      holder.clear();
      holder.insert("value", shielded(value_text));  // shown through as_written, like parsed text
    }
    found[*index] = {holder.get("value"), "from --set"};
  }
}

// ---- Checking and storing each value ------------------------------------------------------------

/// "contact.restitution = 1.5" plus `problem`, plus where the value came from.
[[noreturn]] void fail_value(const KeySpec& spec, const FoundValue& found,
                             const std::string& problem) {
  fail(std::string(spec.name) + " = " + shown_value(*found.node) + problem + " (" + found.origin +
       ")");
}

[[noreturn]] void fail_range(const KeySpec& spec, const FoundValue& found) {
  fail_value(spec, found, " is out of range: allowed " + schema::allowed_text(spec));
}

std::string expected_number(const KeySpec& spec) {
  return spec.auto_word.empty() ? ": expected a number"
                                : ": expected a number or " + schema::quote_string(spec.auto_word);
}

double read_real(const KeySpec& spec, const FoundValue& found) {
  double value = 0;
  if (const auto* real = found.node->as_floating_point()) {
    value = real->get();
  } else if (const auto* integer = found.node->as_integer()) {
    value = static_cast<double>(integer->get());  // integers are welcome where a real is expected
  } else {
    fail_value(spec, found, expected_number(spec));
  }
  if (!std::isfinite(value)) {
    fail_value(spec, found, " is not a finite number: allowed " + schema::allowed_text(spec));
  }
  if (!spec.range.contains(value)) fail_range(spec, found);
  return value == 0 ? 0.0 : value;  // -0.0 would write back as "-0.0"; one zero is enough
}

std::int64_t read_integer(const KeySpec& spec, const FoundValue& found) {
  if (const auto* integer = found.node->as_integer()) {
    if (!spec.range.contains(static_cast<double>(integer->get()))) fail_range(spec, found);
    return integer->get();
  }
  const auto* real = found.node->as_floating_point();
  if (real == nullptr) fail_value(spec, found, ": expected an integer");
  // A real with no fractional part (1e4, 14641.0) is the integer the user meant.
  const double value = real->get();
  if (!std::isfinite(value)) {
    fail_value(spec, found, " is not a finite number: allowed " + schema::allowed_text(spec));
  }
  if (value != std::trunc(value)) {
    fail_value(spec, found, ": expected an integer, not a number with a fractional part");
  }
  constexpr double kInt64Limit = 9223372036854775808.0;  // 2^63: casting at or past it is undefined
  if (!spec.range.contains(value) || value < -kInt64Limit || value >= kInt64Limit) {
    fail_range(spec, found);
  }
  return static_cast<std::int64_t>(value);
}

bool read_bool(const KeySpec& spec, const FoundValue& found) {
  const auto* flag = found.node->as_boolean();
  if (flag == nullptr) fail_value(spec, found, ": expected true or false");
  return flag->get();
}

std::string read_choice(const KeySpec& spec, const FoundValue& found) {
  const auto* text = found.node->as_string();
  if (text == nullptr) {
    fail_value(spec, found, ": expected a string: " + schema::allowed_text(spec));
  }
  const std::string& value = text->get();
  if (std::find(spec.choices.begin(), spec.choices.end(), value) == spec.choices.end()) {
    fail_value(spec, found, " is not allowed: allowed " + schema::allowed_text(spec));
  }
  return value;
}

void store_value(const KeySpec& spec, const FoundValue& found, SceneConfig& config) {
  std::visit(
      Overloaded{
          [&](double& (*field)(SceneConfig&)) { field(config) = read_real(spec, found); },
          [&](std::int64_t& (*field)(SceneConfig&)) { field(config) = read_integer(spec, found); },
          [&](bool& (*field)(SceneConfig&)) { field(config) = read_bool(spec, found); },
          [&](std::string& (*field)(SceneConfig&)) { field(config) = read_choice(spec, found); },
          [&](std::optional<double>& (*field)(SceneConfig&)) {
            const auto* text = found.node->as_string();
            if (text != nullptr && !spec.auto_word.empty() && text->get() == spec.auto_word) {
              field(config).reset();
            } else {
              field(config) = read_real(spec, found);
            }
          },
          [&](std::optional<std::int64_t>& (*field)(SceneConfig&)) {
            field(config) = read_integer(spec, found);
          },
      },
      spec.field);
}

// ---- Checks across keys -------------------------------------------------------------------------

const KeySpec& spec_of(std::string_view full_name) {
  return schema::keys()[*key_index(full_name)];
}

/// Constant-volume scenes need their two keys; pressure-controlled scenes must leave them out.
void check_combinations(const SceneConfig& config, const std::vector<FoundValue>& found) {
  const FlowConfig& flow = config.flow;
  struct ConstantVolumeKey {
    std::string_view name;
    const std::optional<double>& value;
    std::string_view meaning;
  };
  const ConstantVolumeKey constant_volume_keys[] = {
      {"flow.packing_fraction", flow.packing_fraction, "the packing the grains are compressed to"},
      {"flow.shear_rate", flow.shear_rate, "the imposed shear rate"}};

  if (!flow.pressure_control) {
    std::string needed;
    std::vector<std::string_view> missing;
    for (const ConstantVolumeKey& key : constant_volume_keys) {
      needed += (needed.empty() ? "" : " and ") + std::string(key.name) + " (" +
                std::string(key.meaning) + ", " + schema::allowed_text(spec_of(key.name)) + ")";
      if (!key.value) missing.push_back(key.name);
    }
    if (missing.empty()) return;
    const FoundValue& switch_found = found[*key_index("flow.pressure_control")];
    std::string message = "flow.pressure_control = false (constant volume, " + switch_found.origin +
                          ") needs " + needed + "; " + std::string(missing[0]);
    message +=
        missing.size() == 1 ? " is missing" : " and " + std::string(missing[1]) + " are missing";
    fail(message);
  }
  for (const ConstantVolumeKey& key : constant_volume_keys) {
    const FoundValue& key_found = found[*key_index(key.name)];
    if (key_found.node == nullptr) continue;
    fail(std::string(key.name) + " = " + schema::format_real(*key.value, true) + " (" +
         key_found.origin +
         ") is only for constant volume, but flow.pressure_control = true: there the packing "
         "and the shear rate follow from flow.pressure and flow.inertial_number; remove " +
         std::string(key.name) + ", or set flow.pressure_control = false");
  }
}

// ---- Writing ------------------------------------------------------------------------------------

/// The TOML text of a field's value; nullopt for an absent optional that has no word for absence.
std::optional<std::string> value_text(const KeySpec& spec, SceneConfig& config) {
  return std::visit(
      Overloaded{
          [&](double& (*field)(SceneConfig&)) -> std::optional<std::string> {
            return schema::format_real(field(config), true);
          },
          [&](std::int64_t& (*field)(SceneConfig&)) -> std::optional<std::string> {
            return std::to_string(field(config));
          },
          [&](bool& (*field)(SceneConfig&)) -> std::optional<std::string> {
            return field(config) ? "true" : "false";
          },
          [&](std::string& (*field)(SceneConfig&)) -> std::optional<std::string> {
            return schema::quote_string(field(config));
          },
          [&](std::optional<double>& (*field)(SceneConfig&)) -> std::optional<std::string> {
            if (field(config)) return schema::format_real(*field(config), true);
            if (!spec.auto_word.empty()) return schema::quote_string(spec.auto_word);
            return std::nullopt;
          },
          [&](std::optional<std::int64_t>& (*field)(SceneConfig&)) -> std::optional<std::string> {
            if (field(config)) return std::to_string(*field(config));
            return std::nullopt;
          },
      },
      spec.field);
}

}  // namespace

SceneConfig parse_config(std::string_view toml_text, std::string_view source_name,
                         const std::vector<std::string>& overrides) {
  toml::table root;
#if TOML_EXCEPTIONS
  try {
    root = toml::parse(shielded(toml_text), source_name);
  } catch (const toml::parse_error& error) {
    const auto& where = error.source().begin;
    fail(printable(source_name) + ":" + std::to_string(where.line) + ":" +
         std::to_string(where.column) + ": TOML syntax error: " +
         printable(as_written(error.description()), kShownDescriptionChars));
  }
#else
  toml::parse_result result = toml::parse(shielded(toml_text), source_name);
  if (!result) {
    const auto& where = result.error().source().begin;
    fail(printable(source_name) + ":" + std::to_string(where.line) + ":" +
         std::to_string(where.column) + ": TOML syntax error: " +
         printable(as_written(result.error().description()), kShownDescriptionChars));
  }
  root = std::move(result).table();
#endif

  std::vector<FoundValue> found(schema::keys().size());
  gather_file_values(root, source_name, found);
  std::deque<toml::table> override_values;
  gather_overrides(overrides, override_values, found);

  SceneConfig config;
  for (std::size_t i = 0; i < found.size(); ++i) {
    if (found[i].node != nullptr) store_value(schema::keys()[i], found[i], config);
  }
  check_combinations(config, found);
  return config;
}

SceneConfig load_config(const std::filesystem::path& path,
                        const std::vector<std::string>& overrides) {
  const std::string name = path.string();
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    fail("cannot read " + shown_name(name) + ": it is a directory, not a config file");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) fail("cannot read " + shown_name(name) + ": " + std::strerror(errno));
  const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (file.bad()) fail("cannot read " + shown_name(name) + ": read error");
  return parse_config(text, name, overrides);
}

std::string to_toml(const SceneConfig& config) {
  SceneConfig resolved = config;  // the field accessors take a mutable config
  SceneConfig defaults;
  std::string text =
      "# shearcell scene config, fully resolved: every key, defaults included.\n"
      "# Above each key: what it is | the allowed values | its default.\n";
  std::string_view section;
  for (const KeySpec& spec : schema::keys()) {
    if (spec.section() != section) {
      section = spec.section();
      text += "\n[" + std::string(section) + "]\n";
    }
    const std::optional<std::string> default_text = value_text(spec, defaults);
    text += "# " + std::string(spec.description) + " | allowed " + schema::allowed_text(spec) +
            " | default " + default_text.value_or("absent") + "\n";
    if (spec.name == "cell.height" && resolved.grains.count) {
      // The count sets the cell size (Scene): what ran is recorded, not a height nothing used.
      text += "# " + std::string(spec.leaf()) +
              " is not used: grains.count sets the cell size (summary.json cell_height is the "
              "measured one)\n";
    } else if (const std::optional<std::string> value = value_text(spec, resolved)) {
      text += std::string(spec.leaf()) + " = " + *value + "\n";
    } else {
      text += "# " + std::string(spec.leaf()) + " is absent\n";
    }
  }
  return text;
}

}  // namespace shearcell
