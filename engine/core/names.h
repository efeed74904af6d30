#pragma once
// The choice list of an error message, from an enum's own name table: {"a", "b", "c"} ->
// "a, b or c", so that a message such as "light kind 'x': use directional, point, spot or area"
// cannot drift from the names the parser takes. And Lower, for the names matched without case
// (file extensions, camera and model names).
#include <cctype>
#include <span>
#include <string>
#include <string_view>

namespace vircam {

inline std::string ChoiceList(std::span<const std::string_view> names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) s += i + 1 == names.size() ? " or " : ", ";
    s += names[i];
  }
  return s;
}

// ASCII lower case (not the locale's: names and extensions are ASCII).
inline std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace vircam
