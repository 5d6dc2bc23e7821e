#include "src/io/summary_json.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "src/core/errors.h"
#include "src/core/quoted_string.h"
#include "src/core/shortest_text.h"
#include "src/io/atomic_file.h"

namespace shearcell::io {

std::string json_quoted(std::string_view text) {
  return quoted_string(text);
}

std::string json_number(double value) {
  if (!std::isfinite(value)) return "null";
  return shortest_text(value);
}

namespace {

void set_in_order(std::vector<std::pair<std::string, SummaryJson::Value>>& entries,
                  std::string_view key, SummaryJson::Value value) {
  const auto found = std::find_if(entries.begin(), entries.end(),
                                  [key](const auto& entry) { return entry.first == key; });
  if (found != entries.end()) {
    found->second = std::move(value);
  } else {
    entries.emplace_back(std::string(key), std::move(value));
  }
}

}  // namespace

void SummaryJson::set(std::string_view key, double value) {
  set_in_order(entries_, key, value);
}
void SummaryJson::set(std::string_view key, std::int64_t value) {
  set_in_order(entries_, key, value);
}
void SummaryJson::set(std::string_view key, std::string value) {
  set_in_order(entries_, key, std::move(value));
}
void SummaryJson::set(std::string_view key, bool value) {
  set_in_order(entries_, key, value);
}
void SummaryJson::set(std::string_view key, std::vector<std::string> value) {
  set_in_order(entries_, key, std::move(value));
}

bool SummaryJson::contains(std::string_view key) const {
  return find(key) != nullptr;
}

const SummaryJson::Value* SummaryJson::find(std::string_view key) const {
  for (const auto& [name, value] : entries_) {
    if (name == key) return &value;
  }
  return nullptr;
}

std::string SummaryJson::to_string() const {
  using Json = nlohmann::ordered_json;
  Json object = Json::object();  // keeps keys in insertion order
  for (const auto& entry : entries_) {
    // (No structured binding here: clang 14 cannot capture one in a lambda.)
    const std::string& key = entry.first;
    std::visit(
        [&](const auto& held) {
          if constexpr (std::is_same_v<std::decay_t<decltype(held)>, double>) {
            object[key] = std::isfinite(held) ? Json(held) : Json(nullptr);
          } else {
            object[key] = held;
          }
        },
        entry.second);
  }
  // Indent 2: one key per line. Bytes that are not UTF-8 become U+FFFD rather than an exception,
  // so a stray byte in a string cannot cost the summary at the end of a run.
  return object.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

void SummaryJson::write_atomically(const std::filesystem::path& path) const {
  write_text_atomically(path, to_string());
}

SummaryJson SummaryJson::parse(std::string_view text, std::string_view source_name) {
  using Json = nlohmann::ordered_json;
  const auto error = [source_name](const std::string& what) {
    return InputError("'" + std::string(source_name) + "': " + what);
  };
  Json document;
  try {
    document = Json::parse(text);
  } catch (const Json::exception& failure) {
    // what() reads "[json.exception.parse_error.101] parse error at line 3, column 5: ...", or
    // "[json.exception.out_of_range.406] number overflow parsing '1e999'"; the bracketed id means
    // nothing to whoever edits the file.
    const std::string_view what = failure.what();
    const std::size_t id_end = what.find("] ");
    throw error(std::string(id_end == std::string_view::npos ? what : what.substr(id_end + 2)));
  }
  if (!document.is_object()) {
    throw error("expected a JSON object {...}, found " + std::string(document.type_name()));
  }
  SummaryJson summary;
  for (const auto& item : document.items()) {
    const std::string& key = item.key();
    const Json& value = item.value();
    switch (value.type()) {
      case Json::value_t::number_integer:
        summary.set(key, value.get<std::int64_t>());
        break;
      case Json::value_t::number_unsigned: {
        // nlohmann reads every non-negative integer as unsigned; beyond int64 it becomes a double.
        const auto integer = value.get<std::uint64_t>();
        if (integer <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
          summary.set(key, static_cast<std::int64_t>(integer));
        } else {
          summary.set(key, static_cast<double>(integer));
        }
        break;
      }
      case Json::value_t::number_float:
        summary.set(key, value.get<double>());
        break;
      case Json::value_t::boolean:
        summary.set(key, value.get<bool>());
        break;
      case Json::value_t::string:
        summary.set(key, value.get<std::string>());
        break;
      case Json::value_t::null:
        summary.set(key, std::numeric_limits<double>::quiet_NaN());
        break;
      case Json::value_t::array: {
        std::vector<std::string> texts;
        for (const Json& element : value) {
          if (!element.is_string())
            throw error("the value of " + json_quoted(key) + " is a nested list holding a " +
                        std::string(element.type_name()) +
                        "; the only list a summary holds is one of strings");
          texts.push_back(element.get<std::string>());
        }
        summary.set(key, std::move(texts));
        break;
      }
      default:
        throw error(
            "the value of " + json_quoted(key) + " is a nested " + std::string(value.type_name()) +
            "; a summary is one flat object of numbers, booleans, strings, null and lists of "
            "strings");
    }
  }
  return summary;
}

SummaryJson SummaryJson::read(const std::filesystem::path& path) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) {
    std::error_code error;
    throw InputError("cannot read '" + path.string() + "': " +
                     (std::filesystem::exists(path, error) ? "permission denied or unreadable"
                                                           : "no such file"));
  }
  std::ostringstream contents;
  contents << stream.rdbuf();
  return parse(contents.str(), path.string());
}

namespace {

/// A numeric value (booleans as 0/1), or nullopt for strings and lists.
std::optional<double> as_number(const SummaryJson::Value& value) {
  if (const auto* real = std::get_if<double>(&value)) return *real;
  if (const auto* integer = std::get_if<std::int64_t>(&value)) return static_cast<double>(*integer);
  if (const auto* flag = std::get_if<bool>(&value)) return *flag ? 1.0 : 0.0;
  return std::nullopt;
}

}  // namespace

double SummaryJson::number(std::string_view key) const {
  const Value* value = find(key);
  const std::optional<double> n = value ? as_number(*value) : std::nullopt;
  return n.value_or(std::numeric_limits<double>::quiet_NaN());
}

std::map<std::string, double> SummaryJson::read_numbers(const std::filesystem::path& path) {
  const SummaryJson summary = read(path);
  std::map<std::string, double> numbers;
  for (const auto& [key, value] : summary.entries()) {
    if (const std::optional<double> n = as_number(value)) numbers[key] = *n;
  }
  return numbers;
}

}  // namespace shearcell::io
