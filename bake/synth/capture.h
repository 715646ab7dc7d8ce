#pragma once
// Synthetic capture of a built-in scene: "photographs" on a street-level arc (or, for
// facade-levels, from two heights) and ground-truth images along a novel camera path, ray traced
// with Embree from the true geometry.
//
// Rendering: the scene's light model (geometry/facade.h): Lambertian surfaces, plus the scene's
// Blinn-Phong lobe where it has one (facade-specular, shaded from each image's own eye), under a
// directional sun plus ambient light, hard shadows from shadow rays against the true geometry,
// the scene's sky for misses. Photographs are lit with the sun scaled by photo_sun_scale
// (facade-light), ground-truth frames always with the nominal sun. Every
// pixel averages samples_per_pixel multi-jittered samples (one per cell of a stratified grid over
// the pixel, and one per 1/spp column and row), with equal weights (a box filter), so edges are
// antialiased: an aliased edge would itself register as Mach bands. The jitter is a hash of (camera name, pixel, sample), so an image is the same bit for bit
// for any thread count. Cameras must be undistorted (their distortion is ignored).
//
// Output layout of write_capture (DIR):
//   DIR/cameras.json           photo cameras (runtime/io/camera_json.h), named photo_00, photo_01..
//   DIR/photos/photo_00.png..  the photographs, sRGB-encoded 8-bit
//   DIR/path/cameras.json      path cameras, named path_000..; "image" = the ground-truth frame
//   DIR/path/path_000.png..    ground-truth frames
//   DIR/orbit/cameras.json     off-path cameras (capture_orbit_cameras), named orbit_000..;
//   DIR/orbit/orbit_000.png..  "image" = their ground-truth frames (when orbit_count > 0)
//   DIR/proxy.obj              the proxy plane with its uvs
//   DIR/scene.json             scene name, light, counts and sizes (deterministic: no timings);
//                              where the scene has them, "photo_layout", the light's "specular"
//                              lobe and "photo_sun_scales" ([{"camera", "sun_scale"}] per photo)

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/facade.h"
#include "geometry/ray_scene.h"
#include "runtime/camera.h"
#include "runtime/image.h"
#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex {

struct CaptureOptions {
  SceneKind scene = SceneKind::facade;
  int photo_count = 8;         // photographs on the arc; >= 1
  int photo_width = 1024;      // pixels
  int photo_height = 768;
  int frame_count = 48;        // ground-truth frames along the novel path; 0 = no path
  int frame_width = 1280;      // pixels
  int frame_height = 720;
  int orbit_count = 24;        // ground-truth frames off the path and the photos' directions
                               // (capture_orbit_cameras), the frames' size; 0 = none
  int samples_per_pixel = 4;   // stratified jittered samples per pixel, box-filtered; >= 1
};

// Counts within range (sizes 1..16384, photos 1..1000, frames and orbit frames 0..10000, samples
// 1..1024).
Status validate(const CaptureOptions& options);

// Photograph cameras: `count` views on a street-level arc in front of the façade, azimuths evenly
// spread over -40..+40 degrees about the façade normal (left to right), distances between 8 and
// 12 m from the façade centre varying from view to view, eye heights 1.6..1.8 m, all aimed near
// the façade centre with a 66 degree horizontal field of view, so the façade fills most of the
// frame. Named photo_00.., image "photos/photo_00.png" (relative to the capture folder).
// With PhotoLayout::street_and_upper_floors (facade-levels) the even-numbered views are exactly
// those street views, and the odd-numbered ones, at the same evenly spread azimuths, are taken
// from upper-floor windows across the street: 14..18 m from the façade centre, eye heights
// 6..10 m, both varying from view to view, aimed down at a point half a metre below the façade
// centre with a 54 degree horizontal field of view (a longer lens from farther away: the whole
// façade fills most of the frame at about the street views' resolution). Left to right,
// consecutive photographs alternate between the street and the upper floors.
std::vector<Camera> capture_photo_cameras(const ProceduralScene& scene, int count, int width,
                                          int height);

// Novel-view cameras: a smooth path at 2.4..2.8 m height and about 11 m radius (higher and at a
// different distance than the photographs) sweeping -34..+34 degrees, the aim drifting slowly
// across the façade, 74 degree horizontal field of view (the whole façade height fits a 16:9
// frame). With the default 48 frames there are
// about eight frames between neighbouring photographs, dense enough that switches of source camera
// (popping) show. Named path_000.., image "path/path_000.png".
std::vector<Camera> capture_path_cameras(const ProceduralScene& scene, int count, int width,
                                         int height);

// Off-path cameras, for what a viewer sees beyond the capture: `count` views on a closed loop in
// the directions from the façade centre, parameter s = i / count. Azimuth 70 sin(2 pi s) degrees
// about the façade normal, 30 degrees beyond the photographs' +-40 at either end; the eye's
// elevation as seen from the centre -13 - 25 cos(2 pi s) degrees, where the street photographs
// see it from about -13: from 38 degrees below (close to the ground, looking up) at s = 0 to 12
// above (looking down) at s = 1/2. 10 m from the centre, closer where the eye would be under 0.4 m
// above the ground; aimed at the centre with the path's 74 degree horizontal field of view.
// Named orbit_000.., image "orbit/orbit_000.png".
std::vector<Camera> capture_orbit_cameras(const ProceduralScene& scene, int count, int width, int height);

struct RenderStats {
  uint64_t primary_rays = 0;
  uint64_t shadow_rays = 0;
  uint64_t rays() const { return primary_rays + shadow_rays; }
};

// Renders one view (linear-light RGB, camera.width x camera.height) with TBB over 16x16 tiles and
// Embree's 16-wide ray packets. `rays` must be built from scene.geometry. Adds its ray counts to
// *stats when given. samples_per_pixel < 1 is taken as 1. The sun's radiance is multiplied by
// `sun_scale` (1 = the scene's nominal light, 0 = ambient and sky only, negative taken as 0); the
// ambient light and the sky stay as they are.
Image trace_view(const ProceduralScene& scene, const RayScene& rays, const Camera& camera,
                  int samples_per_pixel, RenderStats* stats = nullptr, float sun_scale = 1.f);

struct Capture {
  CaptureOptions options;
  ProceduralScene scene;
  std::vector<Camera> photo_cameras;  // image paths relative to the capture folder
  std::vector<Image> photos;          // linear RGB, one per photo camera
  std::vector<float> photo_sun_scales;  // per photo camera, the sun_scale it was rendered with
                                        // (photo_sun_scale: 1 except in facade-light)
  std::vector<Camera> path_cameras;
  std::vector<Image> path_frames;     // linear RGB ground truth, one per path camera
  std::vector<Camera> orbit_cameras;  // capture_orbit_cameras
  std::vector<Image> orbit_frames;    // linear RGB ground truth, one per orbit camera
  RenderStats stats;                  // rays cast for all the images
  double seconds = 0;                 // wall-clock time of building and rendering
};

// Builds the scene and renders everything in memory. Progress stage "capture" advances per
// image; a callback returning false cancels with an error. Errors: invalid options, Embree
// failure, cancellation.
Result<Capture> capture_scene(const CaptureOptions& options, const ProgressFn& progress = {});

// Writes the layout above into `dir` (created if needed). Each file is written to a temporary
// name and renamed into place, the camera files last; on failure every file written by this call
// (and any folder it created) is removed again and the error names the file.
Status write_capture(const Capture& capture, const std::string& dir);

// "1024x768" -> 1024, 768. Both positive and at most 16384; the error quotes the text.
Status parse_image_size(const std::string& text, int* width, int* height);

}  // namespace machtex
