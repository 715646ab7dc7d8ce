#pragma once
// The built-in procedural scenes (issue 2, "Built-in scene"): a street façade whose true geometry
// has relief that a plane proxy does not model, and a flat painted wall for correctness checks.
//
// Axes and units (DESIGN.md): metres, right-handed, +z up. The façade lies in the plane y = 0 and
// faces -y; the street (ground plane z = 0) and every camera are at y < 0. The façade rectangle
// is x in [-6, 6], z in [0, 8]; relief goes into the wall (+y: window and door recesses) and out
// of it (-y: pilasters, sills, hoods, string course, cornice, balcony, lamp post).
//
// Everything is plain data: build_scene() returns meshes with a material per triangle, the light,
// and the procedural albedo is a pure function of (scene, material, world point), so the renderer
// (bake/capture.h) and tests can evaluate it anywhere, at any sampling rate.

#include <glm/glm.hpp>

#include <cstdint>
#include <string>

#include "geometry/mesh.h"

namespace machtex {

enum class SceneKind {
  facade,        // plain rendered (plaster) wall: sparse, strong edges (frames, bars, railing, trim)
  facade_brick,  // the same building with the wall in brick courses: a dense texture
  flat,          // a painted wall in the plane y = 0, no relief, no occluder (ground plane only)
};

// "facade", "facade-brick", "flat".
const char* to_string(SceneKind kind);
// Parses the names above; false (and *kind untouched) for anything else.
bool parse_scene_kind(const std::string& name, SceneKind* kind);
// "facade|facade-brick|flat", for help texts and error messages.
const char* scene_kind_names();

// Material ids stored in Mesh::materials (one per triangle).
enum SceneMaterial : uint32_t {
  kMaterialWall = 0,       // the wall's finish: plaster, brick or the flat painting
  kMaterialTrim = 1,       // stone: pilasters, sills, hoods, string course, cornice, balcony slab
  kMaterialFrame = 2,      // painted window and door frames, glazing bars
  kMaterialGlass = 3,      // window panes at the back of the recesses
  kMaterialReveal = 4,     // the plastered sides of the recesses
  kMaterialDoor = 5,       // the door leaf
  kMaterialRailing = 6,    // the balcony's iron railing
  kMaterialLampPost = 7,   // the free-standing occluder
  kMaterialLampGlass = 8,  // the lantern on top of it
  kMaterialGround = 9,     // the street (z = 0, y < 0)
  kMaterialSideWall = 10,  // the building's sides and roof, outside the façade rectangle
  kMaterialCount = 11,
};

// Dimensions of the relief, in metres, shared by the builder and the tests.
struct FacadeDimensions {
  float min_x = -6.f, max_x = 6.f;  // the façade rectangle (and the proxy)
  float min_z = 0.f, max_z = 8.f;
  float recess_depth = 0.25f;      // windows and door: glass / door leaf at y = +recess_depth
  float pilaster_depth = 0.2f;     // pilasters stand proud to y = -pilaster_depth
  float cornice_depth = 0.22f;     // the cornice's deepest step, y = -cornice_depth
  float balcony_depth = 0.8f;      // slab and railing reach y = -balcony_depth
  glm::vec3 lamp_post{-2.8f, -2.0f, 0.f};  // foot of the free-standing occluder
  float lamp_post_height = 4.2f;
};

struct ProceduralScene {
  std::string name;  // to_string(kind)
  SceneKind kind = SceneKind::facade;
  FacadeDimensions dimensions;
  // The true geometry, one material per triangle, flat per-vertex normals, no uvs. Closed boxes
  // where the relief is proud; faces hidden against the wall are left out.
  Mesh geometry;
  // The proxy: the plane of the façade rectangle, 4 vertices, 2 triangles counter-clockwise seen
  // from -y, normals -y, uvs with (0, 0) at the top-left (x = -6, z = 8) and (1, 1) at the
  // bottom-right (x = 6, z = 0) (DESIGN.md atlas convention).
  Mesh proxy;
  // Light, linear: radiance = albedo * (sun_radiance * max(0, n.to_sun) * unshadowed + ambient).
  // The sun comes from the upper left in front of the wall so that recesses, pilasters, the
  // cornice, the balcony and the lamp post cast visible shadows; the values keep the brightest
  // lit surface below 1 (nothing clips in 8-bit sRGB).
  glm::vec3 to_sun{0.f, -1.f, 0.f};  // unit vector towards the sun
  glm::vec3 sun_radiance{1.f};
  glm::vec3 ambient{0.25f};
  // Rays that miss everything: sky_horizon at the horizon blending to sky_zenith straight up.
  glm::vec3 sky_horizon{0.5f};
  glm::vec3 sky_zenith{0.3f};
  glm::vec3 look_target{0.f, 0.f, 4.f};  // the façade's centre, where cameras aim
};

// Builds a scene. Deterministic: the same kind gives the same meshes, bit for bit.
ProceduralScene build_scene(SceneKind kind);

// Linear-light albedo in [0, 1] of `material` at `world_point` (a point on a triangle of that
// material). Pure and thread-safe. Unknown materials give a loud magenta.
glm::vec3 scene_albedo(const ProceduralScene& scene, uint32_t material, const glm::vec3& world_point);

// Sky radiance for a ray that hits nothing (unit direction).
glm::vec3 scene_sky(const ProceduralScene& scene, const glm::vec3& direction);

}  // namespace machtex
