// The light kinds' name table (engine/core/scene.h): what Python's lights= dicts and Scene.lights name.
#include "engine/core/scene.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

namespace vircam {
namespace {

TEST(LightKindNames, RoundTripEveryKindInEnumOrder) {
  const std::vector<std::string_view> names = LightKindNames();
  ASSERT_EQ(names.size(), 4u);
  const Light::Kind kinds[] = {Light::Kind::Directional, Light::Kind::Point, Light::Kind::Spot, Light::Kind::Area};
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(names[i], LightKindName(kinds[i]));
    EXPECT_EQ(LightKindFromName(names[i]), kinds[i]) << names[i];
  }
  EXPECT_EQ(std::set<std::string_view>(names.begin(), names.end()).size(), names.size()) << "names must be distinct";
  // The names are KHR_lights_punctual's types (docs/rendering.md), plus vircam's "area".
  EXPECT_EQ(LightKindName(Light::Kind::Directional), "directional");
  EXPECT_EQ(LightKindName(Light::Kind::Area), "area");
}

TEST(LightKindNames, AnUnknownNameListsTheValidOnes) {
  for (const char* bad : {"sun", "", "Point", "point "}) {
    try {
      LightKindFromName(bad);
      ADD_FAILURE() << "'" << bad << "' was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), "light kind '" + std::string(bad) + "': use directional, point, spot or area");
    }
  }
}

}  // namespace
}  // namespace vircam
