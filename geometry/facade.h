#pragma once
// The built-in procedural scenes: a street façade whose true geometry
// has relief that a plane proxy does not model, and a flat painted wall for correctness checks;
// plus three variants of the plaster façade for what linear t_n blending exists for (the
// paper's §4.2-4.3 and §6.1): photographs from two heights, a slightly specular finish, and a
// light that changes between photographs.
//
// Axes and units (docs/method.md "Conventions"): metres, right-handed, +z up. The façade lies in the plane y = 0 and
// faces -y; the street (ground plane z = 0) and every camera are at y < 0. The façade rectangle
// is x in [-6, 6], z in [0, 8]; relief goes into the wall (+y: window and door recesses) and out
// of it (-y: pilasters, sills, hoods, string course, cornice, balcony, lamp post).
//
// Everything is plain data: build_scene() returns meshes with a material per triangle, the light,
// and the procedural albedo is a pure function of (scene, material, world point), so the renderer
// (bake/synth/capture.h) and tests can evaluate it anywhere, at any sampling rate.

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace machtex {

enum class SceneKind {
  facade,        // plain rendered (plaster) wall: sparse, strong edges (frames, bars, railing, trim)
  facade_brick,  // the same building with the wall in brick courses: a dense texture
  flat,          // a painted wall in the plane y = 0, no relief, no occluder (ground plane only)
  // Variants of `facade`: the same meshes, proxy, albedo and novel path; only what is named differs.
  facade_levels,    // photographs alternately from the street and from upper floors opposite
  facade_specular,  // plaster and trim with a small Blinn-Phong lobe (view-dependent shading)
  facade_light,     // the sun's radiance changes from photograph to photograph
};

// "facade", "facade-brick", "flat", "facade-levels", "facade-specular", "facade-light".
const char* to_string(SceneKind kind);
// Parses the names above; false (and *kind untouched) for anything else.
bool parse_scene_kind(const std::string& name, SceneKind* kind);
// "facade|facade-brick|flat|facade-levels|facade-specular|facade-light", for help texts and
// error messages.
const char* scene_kind_names();

// Where a scene's photographs are taken from (bake/synth/capture.h, capture_photo_cameras).
enum class PhotoLayout {
  street_arc,  // one arc at eye height in the street (every scene but facade-levels)
  // Even-numbered photographs on the street arc, odd-numbered ones from upper-floor windows across
  // the street (eye heights 6..10 m, 14..18 m away, looking down), azimuths interleaved, so
  // consecutive photographs alternate between the two heights: not one arc.
  street_and_upper_floors,
};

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
  // bottom-right (x = 6, z = 0) (docs/method.md "Conventions", atlas).
  Mesh proxy;
  // Light, linear:
  //   radiance = albedo * ambient
  //            + sun_radiance * sun_scale * (albedo * n.to_sun + specular) * unshadowed
  // where n.to_sun > 0 (the first line alone where it is not), with sun_scale = 1 except in the
  // photographs of facade-light (photo_sun_scale) and `specular` the Blinn-Phong lobe of
  // scene_specular towards the image's eye (0 unless specular_strength > 0). The sun comes from
  // the upper left in front of the wall so that recesses, pilasters, the cornice, the balcony and
  // the lamp post cast visible shadows; the values keep the brightest lit surface below 1 (nothing
  // clips in 8-bit sRGB), in every scene and every photograph.
  glm::vec3 to_sun{0.f, -1.f, 0.f};  // unit vector towards the sun
  glm::vec3 sun_radiance{1.f};
  glm::vec3 ambient{0.25f};
  // View-dependent reflection (facade-specular): on the materials whose bit (1u << material) is
  // set in specular_materials, the sun adds specular_strength * max(0, n.h)^specular_exponent per
  // unit sun radiance, h the unit half vector between to_sun and the direction to the viewer
  // (Blinn-Phong, unnormalised, untinted: the sun's colour). 0 = Lambertian, the default.
  float specular_strength = 0.f;
  float specular_exponent = 1.f;
  uint32_t specular_materials = 0;
  // Light that changes between photographs (facade-light): photograph i is lit by
  // sun_radiance * photo_sun_scales[i % size] (a passing cloud: the sun dims or brightens, the sky
  // and the ambient light stay); empty = 1 for every photograph. Ground-truth frames are always
  // rendered under the nominal light (scale 1).
  std::vector<float> photo_sun_scales;
  // Where the photographs are taken from: street_arc in every scene but facade-levels.
  PhotoLayout photo_layout = PhotoLayout::street_arc;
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

// The specular term of the light model above, per unit sun radiance: the lobe on a material that
// carries it, 0 on the others and in every scene without one. `normal` is the unit normal facing
// the viewer, `to_viewer` the unit direction from the point to the eye. Pure and thread-safe.
float scene_specular(const ProceduralScene& scene, uint32_t material, const glm::vec3& normal,
                     const glm::vec3& to_viewer);

// The factor on the sun's radiance in photograph `photo_index` (>= 0): photo_sun_scales cycled,
// 1 when the scene has none.
float photo_sun_scale(const ProceduralScene& scene, int photo_index);

}  // namespace machtex
