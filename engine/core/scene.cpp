#include "engine/core/scene.h"

#include <stdexcept>
#include <string>

#include "engine/core/names.h"

namespace vircam {

namespace {
constexpr Light::Kind kLightKinds[] = {Light::Kind::Directional, Light::Kind::Point, Light::Kind::Spot,
                                       Light::Kind::Area};
}  // namespace

std::string_view LightKindName(Light::Kind kind) {
  switch (kind) {
    case Light::Kind::Directional: return "directional";
    case Light::Kind::Point: return "point";
    case Light::Kind::Spot: return "spot";
    case Light::Kind::Area: return "area";
  }
  return "?";
}

std::vector<std::string_view> LightKindNames() {
  std::vector<std::string_view> names;
  for (Light::Kind k : kLightKinds) names.push_back(LightKindName(k));
  return names;
}

Light::Kind LightKindFromName(std::string_view name) {
  for (Light::Kind k : kLightKinds)
    if (name == LightKindName(k)) return k;
  throw std::invalid_argument("light kind '" + std::string(name) + "': use " + ChoiceList(LightKindNames()));
}

}  // namespace vircam
