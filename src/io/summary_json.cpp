#include "src/io/summary_json.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "src/core/errors.h"
#include "src/io/atomic_file.h"
#include "src/core/quoted_string.h"

namespace shearcell::io {

std::string json_quoted(std::string_view text) { return quoted_string(text); }

std::string json_number(double value) {
  if (!std::isfinite(value)) return "null";
  std::array<char, 32> buffer{};
  // Shortest digits that parse back to the same double (always fits in 24 characters).
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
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

// Recursive descent over the one level of JSON a summary uses.
class FlatObjectParser {
 public:
  FlatObjectParser(std::string_view text, std::string_view source) : text_(text), source_(source) {}

  SummaryJson parse() {
    SummaryJson summary;
    skip_space();
    expect('{', "a JSON object starting with '{'");
    skip_space();
    if (peek() == '}') {
      ++position_;
    } else {
      while (true) {
        skip_space();
        if (peek() != '"') fail("expected a quoted key");
        const std::string key = parse_string();
        skip_space();
        expect(':', "':' after key " + json_quoted(key));
        skip_space();
        std::visit([&](auto&& value) { summary.set(key, std::move(value)); }, parse_value(key));
        skip_space();
        if (peek() == ',') {
          ++position_;
          continue;
        }
        expect('}', "',' or '}' after the value of " + json_quoted(key));
        break;
      }
    }
    skip_space();
    if (position_ != text_.size()) fail("unexpected text after the closing '}'");
    return summary;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    const std::size_t consumed = std::min(position_, text_.size());
    const auto line = 1 + std::count(text_.begin(), text_.begin() + consumed, '\n');
    throw InputError("'" + std::string(source_) + "' line " + std::to_string(line) + ": " + what);
  }

  char peek() const { return position_ < text_.size() ? text_[position_] : '\0'; }

  void expect(char wanted, const std::string& description) {
    if (peek() != wanted) fail("expected " + description);
    ++position_;
  }

  void skip_space() {
    while (position_ < text_.size() && (text_[position_] == ' ' || text_[position_] == '\t' ||
                                        text_[position_] == '\n' || text_[position_] == '\r')) {
      ++position_;
    }
  }

  bool consume_word(std::string_view word) {
    if (text_.substr(position_, word.size()) != word) return false;
    position_ += word.size();
    return true;
  }

  SummaryJson::Value parse_value(const std::string& key) {
    const char next = peek();
    if (next == '"') return parse_string();
    if (next == '-' || (next >= '0' && next <= '9')) return parse_number();
    if (consume_word("true")) return true;
    if (consume_word("false")) return false;
    if (consume_word("null")) return std::numeric_limits<double>::quiet_NaN();
    if (next == '{' || next == '[') {
      fail("the value of " + json_quoted(key) + " is nested; a summary is a flat object");
    }
    fail("expected a value for " + json_quoted(key));
  }

  unsigned parse_hex4() {
    unsigned code = 0;
    for (int i = 0; i < 4; ++i) {
      const char c = peek();
      unsigned digit;
      if (c >= '0' && c <= '9') {
        digit = static_cast<unsigned>(c - '0');
      } else if (c >= 'a' && c <= 'f') {
        digit = static_cast<unsigned>(c - 'a' + 10);
      } else if (c >= 'A' && c <= 'F') {
        digit = static_cast<unsigned>(c - 'A' + 10);
      } else {
        fail("expected four hex digits after \\u");
      }
      code = code * 16 + digit;
      ++position_;
    }
    return code;
  }

  static void append_utf8(std::string& out, unsigned code) {
    if (code < 0x80) {
      out += static_cast<char>(code);
    } else if (code < 0x800) {
      out += static_cast<char>(0xc0 | (code >> 6));
      out += static_cast<char>(0x80 | (code & 0x3f));
    } else if (code < 0x10000) {
      out += static_cast<char>(0xe0 | (code >> 12));
      out += static_cast<char>(0x80 | ((code >> 6) & 0x3f));
      out += static_cast<char>(0x80 | (code & 0x3f));
    } else {
      out += static_cast<char>(0xf0 | (code >> 18));
      out += static_cast<char>(0x80 | ((code >> 12) & 0x3f));
      out += static_cast<char>(0x80 | ((code >> 6) & 0x3f));
      out += static_cast<char>(0x80 | (code & 0x3f));
    }
  }

  std::string parse_string() {
    expect('"', "'\"'");
    std::string value;
    while (true) {
      if (position_ >= text_.size()) fail("unterminated string");
      const char c = text_[position_++];
      if (c == '"') return value;
      if (static_cast<unsigned char>(c) < 0x20) fail("control character inside a string");
      if (c != '\\') {
        value += c;
        continue;
      }
      const char escaped = peek();
      ++position_;
      switch (escaped) {
        case '"':
        case '\\':
        case '/':
          value += escaped;
          break;
        case 'b':
          value += '\b';
          break;
        case 'f':
          value += '\f';
          break;
        case 'n':
          value += '\n';
          break;
        case 'r':
          value += '\r';
          break;
        case 't':
          value += '\t';
          break;
        case 'u': {
          unsigned code = parse_hex4();
          // Characters beyond the BMP arrive as a UTF-16 surrogate pair.
          if (code >= 0xd800 && code < 0xdc00) {
            if (!consume_word("\\u")) fail("unpaired UTF-16 surrogate");
            const unsigned low = parse_hex4();
            if (low < 0xdc00 || low >= 0xe000) fail("unpaired UTF-16 surrogate");
            code = 0x10000 + ((code - 0xd800) << 10) + (low - 0xdc00);
          } else if (code >= 0xdc00 && code < 0xe000) {
            fail("unpaired UTF-16 surrogate");
          }
          append_utf8(value, code);
          break;
        }
        default:
          --position_;
          fail("invalid escape in a string");
      }
    }
  }

  // JSON's number grammar exactly (no leading '+', no leading zeros, digits around '.').
  SummaryJson::Value parse_number() {
    const std::size_t begin = position_;
    const auto digits = [&] {
      const std::size_t first = position_;
      while (peek() >= '0' && peek() <= '9') ++position_;
      return position_ - first;
    };
    if (peek() == '-') ++position_;
    if (peek() == '0') {
      ++position_;
    } else if (digits() == 0) {
      fail("malformed number");
    }
    bool integral = true;
    if (peek() == '.') {
      ++position_;
      integral = false;
      if (digits() == 0) fail("malformed number: digits must follow '.'");
    }
    if (peek() == 'e' || peek() == 'E') {
      ++position_;
      integral = false;
      if (peek() == '+' || peek() == '-') ++position_;
      if (digits() == 0) fail("malformed number: digits must follow the exponent");
    }
    const char* first = text_.data() + begin;
    const char* last = text_.data() + position_;
    if (integral) {
      std::int64_t integer = 0;
      const auto result = std::from_chars(first, last, integer);
      if (result.ec == std::errc() && result.ptr == last) return integer;
    }
    double real = 0.0;
    const auto result = std::from_chars(first, last, real);
    if (result.ptr != last) fail("malformed number");
    if (result.ec != std::errc()) fail("number out of the range of a double");
    return real;
  }

  std::string_view text_;
  std::string_view source_;
  std::size_t position_ = 0;
};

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
  if (entries_.empty()) return "{}\n";
  std::string text = "{\n";
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const auto& [key, value] = entries_[i];
    text += "  " + json_quoted(key) + ": ";
    std::visit(
        [&text](const auto& held) {
          using Held = std::decay_t<decltype(held)>;
          if constexpr (std::is_same_v<Held, double>) {
            text += json_number(held);
          } else if constexpr (std::is_same_v<Held, std::int64_t>) {
            text += std::to_string(held);
          } else if constexpr (std::is_same_v<Held, std::string>) {
            text += json_quoted(held);
          } else {
            text += held ? "true" : "false";
          }
        },
        value);
    text += i + 1 < entries_.size() ? ",\n" : "\n";
  }
  return text + "}\n";
}

void SummaryJson::write_atomically(const std::filesystem::path& path) const {
  write_text_atomically(path, to_string());
}

SummaryJson SummaryJson::parse(std::string_view text, std::string_view source_name) {
  return FlatObjectParser(text, source_name).parse();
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

std::map<std::string, double> SummaryJson::read_numbers(const std::filesystem::path& path) {
  const SummaryJson summary = read(path);
  std::map<std::string, double> numbers;
  for (const auto& [key, value] : summary.entries()) {
    if (const auto* real = std::get_if<double>(&value)) {
      numbers[key] = *real;
    } else if (const auto* integer = std::get_if<std::int64_t>(&value)) {
      numbers[key] = static_cast<double>(*integer);
    } else if (const auto* flag = std::get_if<bool>(&value)) {
      numbers[key] = *flag ? 1.0 : 0.0;
    }
  }
  return numbers;
}

}  // namespace shearcell::io
