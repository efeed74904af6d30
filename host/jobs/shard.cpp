#include "host/jobs/shard.h"

#include <charconv>
#include <stdexcept>

namespace vircam {

Shard Shard::Parse(std::string_view text) {
  const std::string what = "shard '" + std::string(text) + "': ";
  const size_t slash = text.find('/');
  if (slash == std::string_view::npos) throw std::invalid_argument(what + "expected I/N, e.g. 0/8");
  auto number = [&](std::string_view s, const char* name) {
    size_t v = 0;
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size())
      throw std::invalid_argument(what + name + " is not a non-negative integer");
    return v;
  };
  Shard s{number(text.substr(0, slash), "I"), number(text.substr(slash + 1), "N")};
  if (s.count == 0) throw std::invalid_argument(what + "N must be >= 1");
  if (s.index >= s.count) throw std::invalid_argument(what + "I must be in 0 .. N-1");
  return s;
}

}  // namespace vircam
