#pragma once
// A string as a double-quoted literal valid both as a TOML basic string and as a JSON string:
// quote, backslash and the C0 controls escaped (\b \t \n \f \r, else \u00XX), DEL as \u007f
// (TOML requires it, JSON allows it); everything else, UTF-8 included, passes through.
#include <string>
#include <string_view>

namespace shearcell {

inline std::string quoted_string(std::string_view text) {
  static constexpr char kHexDigits[] = "0123456789abcdef";
  std::string quoted;
  quoted.reserve(text.size() + 2);
  quoted += '"';
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    switch (c) {
      case '"':
        quoted += "\\\"";
        break;
      case '\\':
        quoted += "\\\\";
        break;
      case '\b':
        quoted += "\\b";
        break;
      case '\t':
        quoted += "\\t";
        break;
      case '\n':
        quoted += "\\n";
        break;
      case '\f':
        quoted += "\\f";
        break;
      case '\r':
        quoted += "\\r";
        break;
      default:
        if (byte < 0x20 || byte == 0x7f) {
          quoted += "\\u00";
          quoted += kHexDigits[byte >> 4];
          quoted += kHexDigits[byte & 0xf];
        } else {
          quoted += c;
        }
    }
  }
  quoted += '"';
  return quoted;
}

}  // namespace shearcell
