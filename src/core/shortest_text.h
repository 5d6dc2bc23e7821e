#pragma once
// A double as the shortest decimal text that reads back to the same double, bit for bit
// (std::to_chars guarantees the round trip): "0.1", "1e+07", "-2.5e-308". Infinities and NaN come
// out as "inf", "-inf", "nan" (callers that write a format without them handle them first).
#include <array>
#include <charconv>
#include <string>

namespace shearcell {

inline std::string shortest_text(double value) {
  std::array<char, 32> buffer{};  // the longest shortest form has 24 characters
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

}  // namespace shearcell
