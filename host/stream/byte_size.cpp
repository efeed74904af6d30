#include "host/stream/byte_size.h"

#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string>

namespace vircam {

size_t ParseByteSize(std::string_view text) {
  const std::string what = "size '" + std::string(text) + "': ";
  std::string t(text);
  for (char& c : t) c = char(std::toupper(static_cast<unsigned char>(c)));
  if (t.size() >= 2 && t.compare(t.size() - 2, 2, "IB") == 0) t.resize(t.size() - 2);
  else if (!t.empty() && t.back() == 'B') t.pop_back();
  double scale = 1;
  if (!t.empty() && std::string("KMGT").find(t.back()) != std::string::npos) {
    scale = std::pow(1024.0, double(std::string("KMGT").find(t.back()) + 1));
    t.pop_back();
  }
  size_t used = 0;
  double v = -1;
  try {
    v = std::stod(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (t.empty() || used != t.size() || !(v > 0) || !std::isfinite(v * scale) || v * scale > 1e18)
    throw std::invalid_argument(what + "expected a positive number of bytes with an optional K, M, G or T, e.g. 2G");
  return size_t(v * scale);
}

}  // namespace vircam
