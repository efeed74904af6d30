#pragma once
// The comma-separated numbers people type ("30,10,0", "0.2,0.3,0.4", "-10,10"): one parser for the
// CLI's numeric lists and the rotation forms, so every such option splits, converts and complains
// the same way. (Lists of names are CLI11's own delimiter: tools/vircam/options.h.)
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace vircam {

// "a,b,c" -> {a, b, c}. Each item must be one number in C's strtod syntax (leading spaces are
// skipped, as strtod does; nothing may follow it). Throws std::invalid_argument "<what> '<text>': '<item>' is not a number".
inline std::vector<double> ParseNumberList(std::string_view text, std::string_view what) {
  std::vector<double> v;
  std::stringstream s{std::string(text)};
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw std::invalid_argument(std::string(what) + " '" + std::string(text) + "': '" + item + "' is not a number");
    }
  }
  return v;
}

}  // namespace vircam
