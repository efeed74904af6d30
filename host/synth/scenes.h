#pragma once
// The procedural scenes of `vircam synth` (docs/synth.md), in the spirit of the 360Loc paper's:
//   atrium     a 28 m courtyard ringed by identical colonnades (32 columns, an architrave, a
//              gallery with a wooden ceiling, brick facades rising to 12 m), a fountain and four
//              planters on the axes, lamp posts; open sky. Symmetric and repetitive.
//   concourse  an 80 m corridor (14 m wide, 7 m high) of ten identical 8 m bays: square pillars,
//              ceiling beams, lamps, benches; shop fronts with a poster and a sign per bay; a
//              skylight strip along the roof.
//   hall       a 42 x 30 m room, 10 m high, with a regular 5 x 3 grid of round pillars, beams,
//              hanging lamps, roof skylights, posters and signs along the walls.
//   hall-periodic  a 50 x 18 m hall, 6 m high, made to break localization (issue 17): floor and
//              ceiling textures repeated unchanged every 5 m (exactly translation-symmetric), two
//              rows of identical pillars 5 m apart at z = +-2.5; the references walk the centre
//              line z = 0, the queries the lines z = +5 (day) and -5 (night), across the pillars.
//              Only the walls (posters, signs, bricks laid cell by cell) tell places apart.
// Repetition is the point (it is what makes localization hard), but not total: every poster and
// every sign (its text names the bay, e.g. "GATE B7") is different, so a place can be told apart.
//
// World frame: glTF's, metres, +y up, the floor at y = 0 (so an upright camera's y axis, which
// points down, is world -y). Ground-plane positions (Vec2f) are (x, z).
// Lights: scene.lights is the day (the sun, a directional light); night_lights are the point lights
// of the lamps, whose geometry is in the mesh with an emissive material. Ambient and background
// (sky) colours for day and night are given separately (scene.h has no ambient).
// Everything is a pure function of the seed (textures.h's SplitMix64).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "engine/core/scene.h"

namespace vircam::synth {

using Vec2f = Eigen::Vector2f;

// Where a camera may stand: inside the union of `regions`, and at least `clearance` + the
// obstacle's own extent away from every obstacle (ground plane, x z).
struct WalkableArea {
  struct Rect {
    Vec2f lo, hi;
  };
  struct Disc {
    Vec2f center;
    float radius = 0;
  };
  std::vector<Rect> regions;
  std::vector<Rect> blocked_rects;
  std::vector<Disc> blocked_discs;
  // Inside a region by `clearance` and `clearance` away from every obstacle.
  bool Contains(const Vec2f& p, float clearance) const;
};

struct SynthScene {
  std::string name;                  // "atrium", ...
  Scene scene;                       // mesh, materials, textures; lights = day lights (the sun)
  Eigen::Vector3f day_ambient = Eigen::Vector3f::Constant(0.3f);    // linear RGB, sky light
  Eigen::Vector3f night_ambient = Eigen::Vector3f::Constant(0.02f);
  Eigen::Vector3f day_background = Eigen::Vector3f(0.45f, 0.62f, 0.85f);  // what rays that miss see
  Eigen::Vector3f night_background = Eigen::Vector3f(0.01f, 0.012f, 0.03f);
  std::vector<Light> night_lights;   // point lights at the lamps
  std::vector<Eigen::Vector3f> lamp_positions;  // the lamps' centres (one per night light)
  WalkableArea walkable;
  std::vector<Vec2f> route;          // a closed loop through the walkable area that trajectories follow
  bool route_open = false;           // the route is a polyline walked from its first point to its last
  float query_offset = 0.7f;         // query trajectories' distance to the side of the route (metres)
  float eye_height = 1.6f;           // metres above the floor
};

SynthScene MakeAtrium(uint64_t seed);
SynthScene MakeConcourse(uint64_t seed);
SynthScene MakeHall(uint64_t seed);
SynthScene MakePeriodicHall(uint64_t seed);

// "atrium", "concourse", "hall", "hall-periodic".
std::vector<std::string> SynthSceneNames();
// The scene of that name; throws std::invalid_argument listing the names otherwise.
SynthScene MakeSynthScene(std::string_view name, uint64_t seed);

}  // namespace vircam::synth
