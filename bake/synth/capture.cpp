// Synthetic capture: Embree ray tracing of the built-in scenes (geometry/facade.h) into
// photographs and ground-truth novel views. See bake/synth/capture.h for the model and the layout.

#include "bake/synth/capture.h"

#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>

#include "geometry/obj_io.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"
#include "runtime/timing.h"

namespace machtex {

namespace {

constexpr double kDegree = M_PI / 180.0;

// ---------------------------------------------------------------------------------------------
// Sampling

uint32_t mix32(uint32_t h) {
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return h;
}

uint32_t name_seed(const std::string& name) {
  uint32_t h = 2166136261u;  // FNV-1a
  for (unsigned char c : name) h = (h ^ c) * 16777619u;
  return mix32(h);
}

// Stratification grid for n samples: columns x rows = n, as square as n allows.
void strata(int n, int* columns, int* rows) {
  int r = int(std::floor(std::sqrt(double(n))));
  while (r > 1 && n % r != 0) --r;
  *rows = std::max(r, 1);
  *columns = n / *rows;
}

constexpr int kTile = 16;      // pixels per tile side
constexpr int kPacket = 16;    // Embree packet width

struct TileRenderer {
  const ProceduralScene& scene;
  const RayScene& rays;
  const Camera& camera;
  int spp;
  int columns, rows;
  uint32_t seed;
  glm::mat3 camera_to_world;
  glm::vec3 centre;
  glm::vec3 sun;  // the scene's sun radiance times the view's sun_scale

  // Renders the tile [x0, x1) x [y0, y1) into `image`; adds the rays cast to the counters.
  void render(int x0, int y0, int x1, int y1, Image* image, uint64_t* primary, uint64_t* shadow) const {
    const int w = x1 - x0, h = y1 - y0;
    const size_t samples = size_t(w) * size_t(h) * size_t(spp);
    // Per-thread scratch, reused from tile to tile (allocation showed up in profiles).
    thread_local std::vector<glm::vec3> dirs;
    thread_local std::vector<int> pixel_of;
    thread_local std::vector<glm::vec3> sum;
    dirs.resize(samples);
    pixel_of.resize(samples);
    sum.assign(size_t(w) * size_t(h), glm::vec3(0.f));
    const float inv_fx = 1.f / float(camera.fx), inv_fy = 1.f / float(camera.fy);
    const float cx = float(camera.cx), cy = float(camera.cy), skew = float(camera.skew);
    // Samples ordered by 2x2 pixel block, then pixel, then sample, so each 16-ray packet covers a
    // small, coherent patch of the image.
    size_t n = 0;
    for (int by = 0; by < h; by += 2)
      for (int bx = 0; bx < w; bx += 2)
        for (int py = by; py < std::min(by + 2, h); ++py)
          for (int px = bx; px < std::min(bx + 2, w); ++px) {
            const int x = x0 + px, y = y0 + py;
            // Multi-jittered samples (Chiu, Shirley and Wang, "Multi-jittered sampling", Graphics
            // Gems IV): one per cell of the columns x rows grid and at the same time one per
            // 1/spp-wide column in x and per 1/spp-high row in y, so a near-vertical or
            // near-horizontal edge sees spp distinct coverage positions rather than sqrt(spp).
            // The fine offsets are rotated per pixel so the pattern does not repeat.
            const uint32_t pixel_hash = mix32(seed ^ mix32(uint32_t(x) * 0x9e3779b1u ^ mix32(uint32_t(y) + 0x632be5abu)));
            const int rotate_x = int(pixel_hash % uint32_t(rows)), rotate_y = int((pixel_hash >> 16) % uint32_t(columns));
            for (int k = 0; k < spp; ++k) {
              const int i = k % columns, j = k / columns;  // coarse cell
              const uint32_t hx = mix32(pixel_hash ^ (uint32_t(k) * 0x85ebca77u));
              const uint32_t hy = mix32(hx + 0x68e31da4u);
              const float jx = float(hx >> 8) * (1.f / 16777216.f);
              const float jy = float(hy >> 8) * (1.f / 16777216.f);
              const float sx = (float(i) + (float((j + rotate_x) % rows) + jx) / float(rows)) / float(columns);
              const float sy = (float(j) + (float((i + rotate_y) % columns) + jy) / float(columns)) / float(rows);
              // Pixel (x, y) covers [x, x + 1) x [y, y + 1) in continuous image coordinates
              // (docs/method.md "Conventions": the top-left pixel's centre is (0.5, 0.5)).
              const float u = float(x) + sx, v = float(y) + sy;
              const float yn = (v - cy) * inv_fy;
              const float xn = (u - cx - skew * yn) * inv_fx;
              // Left unnormalised (Embree does not need unit directions; t then measures depth
              // along the optical axis): the square root and division cost more than the
              // packet traversal in profiles.
              dirs[n] = camera_to_world * glm::vec3(xn, yn, 1.f);
              pixel_of[n] = py * w + px;
              ++n;
            }
          }

    const glm::vec3 to_sun = scene.to_sun;
    const bool specular = scene.specular_strength > 0.f;
    const std::vector<uint32_t>& materials = scene.geometry.materials;
    for (size_t base = 0; base < samples; base += kPacket) {
      const int count = int(std::min<size_t>(kPacket, samples - base));
      int valid[kPacket];
      glm::vec3 origin[kPacket], dir[kPacket];
      for (int i = 0; i < kPacket; ++i) {
        valid[i] = i < count;
        origin[i] = centre;
        dir[i] = i < count ? dirs[base + size_t(i)] : glm::vec3(0, 0, 1);
      }
      RayHit hits[kPacket];
      rays.intersect16(valid, origin, dir, hits);
      *primary += uint64_t(count);

      glm::vec3 radiance[kPacket];
      glm::vec3 direct[kPacket];
      int shadow_valid[kPacket];
      glm::vec3 shadow_origin[kPacket];
      float shadow_far[kPacket];
      int shadow_count = 0;
      for (int i = 0; i < kPacket; ++i) {
        shadow_valid[i] = 0;
        shadow_origin[i] = glm::vec3(0.f);
        shadow_far[i] = 1e30f;
        if (!valid[i]) continue;
        const RayHit& hit = hits[i];
        if (!hit.hit) {
          radiance[i] = scene_sky(scene, glm::normalize(dir[i]));
          continue;
        }
        const glm::vec3 p = origin[i] + hit.t * dir[i];
        glm::vec3 normal = glm::normalize(hit.geometric_normal);
        if (glm::dot(normal, dir[i]) > 0.f) normal = -normal;  // two-sided: face the viewer
        const uint32_t material = hit.triangle < materials.size() ? materials[hit.triangle] : 0u;
        const glm::vec3 albedo = scene_albedo(scene, material, p);
        radiance[i] = albedo * scene.ambient;
        const float cos_sun = glm::dot(normal, to_sun);
        if (cos_sun > 0.f) {
          direct[i] = albedo * sun * cos_sun;
          // Blinn-Phong towards this view's own eye. Left out, not added as zero, in Lambertian
          // scenes, which keeps their images what they were.
          if (specular) direct[i] += sun * scene_specular(scene, material, normal, -glm::normalize(dir[i]));
          // Offset along the normal, growing with depth to cover the hit point's float error.
          shadow_origin[i] = p + normal * (2e-4f * (1.f + hit.t));
          shadow_valid[i] = 1;
          ++shadow_count;
        }
      }
      if (shadow_count > 0) {
        glm::vec3 sun_dir[kPacket];
        for (int i = 0; i < kPacket; ++i) sun_dir[i] = to_sun;
        bool blocked[kPacket];
        rays.occluded16(shadow_valid, shadow_origin, sun_dir, 0.f, shadow_far, blocked);
        *shadow += uint64_t(shadow_count);
        for (int i = 0; i < kPacket; ++i)
          if (shadow_valid[i] && !blocked[i]) radiance[i] += direct[i];
      }
      for (int i = 0; i < count; ++i) sum[size_t(pixel_of[base + size_t(i)])] += radiance[i];
    }

    const float inv = 1.f / float(spp);
    for (int py = 0; py < h; ++py)
      for (int px = 0; px < w; ++px) image->set_rgb(x0 + px, y0 + py, sum[size_t(py * w + px)] * inv);
  }
};

// ---------------------------------------------------------------------------------------------
// Writing

// Removes what a failed write_capture created, newest first.
struct WriteLog {
  std::mutex mutex;
  std::vector<std::string> files;
  std::vector<std::string> folders;
  void add_file(const std::string& path) {
    std::lock_guard<std::mutex> lock(mutex);
    files.push_back(path);
  }
  void roll_back() {
    std::error_code ec;
    for (const std::string& f : files) std::filesystem::remove(f, ec);
    for (auto it = folders.rbegin(); it != folders.rend(); ++it) std::filesystem::remove(*it, ec);  // only if empty
  }
};

Status make_folder(const std::string& path, WriteLog* log) {
  std::error_code ec;
  const bool existed = std::filesystem::is_directory(path, ec);
  if (!existed) {
    // Record every missing ancestor too, so a roll-back leaves the tree as it found it.
    std::vector<std::string> missing;
    for (std::filesystem::path p = std::filesystem::absolute(path, ec); !p.empty() && !std::filesystem::exists(p, ec);
         p = p.parent_path()) {
      missing.push_back(p.string());
      if (p == p.parent_path()) break;
    }
    MACHTEX_RETURN_IF_ERROR(make_directories(path));
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) log->folders.push_back(*it);
  }
  return Status::ok();
}

std::string zero_padded(int i, int width) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%0*d", width, i);
  return buf;
}

nlohmann::json vec3_json(const glm::vec3& v) { return {v.x, v.y, v.z}; }

const char* material_name(uint32_t material) {
  static const char* const names[] = {"wall", "trim", "frame", "glass", "reveal", "door",
                                      "railing", "lamp_post", "lamp_glass", "ground", "side_wall"};
  static_assert(sizeof names / sizeof names[0] == kMaterialCount, "one name per SceneMaterial");
  return material < kMaterialCount ? names[material] : "unknown";
}

}  // namespace

// -----------------------------------------------------------------------------------------------

Status validate(const CaptureOptions& o) {
  auto in = [](int v, int lo, int hi) { return v >= lo && v <= hi; };
  if (!in(o.photo_count, 1, 1000)) return Status::error("photo count must be between 1 and 1000, not " + std::to_string(o.photo_count));
  if (!in(o.frame_count, 0, 10000)) return Status::error("frame count must be between 0 and 10000, not " + std::to_string(o.frame_count));
  if (!in(o.orbit_count, 0, 10000))
    return Status::error("orbit frame count must be between 0 and 10000, not " + std::to_string(o.orbit_count));
  if (!in(o.photo_width, 1, 16384) || !in(o.photo_height, 1, 16384))
    return Status::error("photo size must be between 1 and 16384 pixels per side");
  if (!in(o.frame_width, 1, 16384) || !in(o.frame_height, 1, 16384))
    return Status::error("frame size must be between 1 and 16384 pixels per side");
  if (!in(o.samples_per_pixel, 1, 1024))
    return Status::error("samples per pixel must be between 1 and 1024, not " + std::to_string(o.samples_per_pixel));
  return Status::ok();
}

std::vector<Camera> capture_photo_cameras(const ProceduralScene& scene, int count, int width, int height) {
  std::vector<Camera> cameras;
  const glm::dvec3 centre(scene.look_target);
  for (int i = 0; i < count; ++i) {
    const double s = count == 1 ? 0.5 : double(i) / double(count - 1);
    const double azimuth = (-40.0 + 80.0 * s) * kDegree;
    if (scene.photo_layout == PhotoLayout::street_and_upper_floors && i % 2 == 1) {
      // From a window of the buildings across the street, looking down: a layout off a single
      // arc (the paper's §6.1). Distances and heights vary as on the street. The aim sits below
      // the centre so that the near bottom corner stays in frame at the widest azimuths.
      const double distance = 16.0 + 2.0 * std::sin(2.3 * i + 0.7);            // 14..18 m
      const double eye_height = 6.0 + 4.0 * std::fmod(0.618034 * i + 0.3, 1.0);  // 6..10 m
      const glm::dvec3 eye(centre.x + distance * std::sin(azimuth), centre.y - distance * std::cos(azimuth),
                           eye_height);
      const glm::dvec3 target(centre.x + 0.25 * std::sin(1.7 * i + 0.4), centre.y, centre.z - 0.5 + 0.15 * std::cos(2.1 * i));
      Camera c = look_at_camera("photo_" + zero_padded(i, 2), width, height, 54.0, eye, target, {0, 0, 1});
      c.image = "photos/" + c.name + ".png";
      cameras.push_back(std::move(c));
      continue;
    }
    // Distances and heights vary from view to view without a pattern that follows the azimuth,
    // as a photographer walking along the street would take them.
    const double distance = 10.0 + 2.0 * std::sin(2.3 * i + 0.7);     // 8..12 m
    const double eye_height = 1.6 + 0.2 * std::fmod(0.618034 * i + 0.3, 1.0);  // 1.6..1.8 m
    const glm::dvec3 eye(centre.x + distance * std::sin(azimuth), centre.y - distance * std::cos(azimuth),
                         eye_height);
    // Aim a little below the centre (the frame is wider than tall, the eye below the middle) and
    // jitter it by a few centimetres per view.
    const glm::dvec3 target(centre.x + 0.25 * std::sin(1.7 * i + 0.4), centre.y,
                            centre.z - 0.3 + 0.15 * std::cos(2.1 * i));
    Camera c = look_at_camera("photo_" + zero_padded(i, 2), width, height, 66.0, eye, target, {0, 0, 1});
    c.image = "photos/" + c.name + ".png";
    cameras.push_back(std::move(c));
  }
  return cameras;
}

std::vector<Camera> capture_path_cameras(const ProceduralScene& scene, int count, int width, int height) {
  std::vector<Camera> cameras;
  const glm::dvec3 centre(scene.look_target);
  for (int i = 0; i < count; ++i) {
    const double s = count == 1 ? 0.5 : double(i) / double(count - 1);
    const double azimuth = (-34.0 + 68.0 * s) * kDegree;
    const double radius = 11.0 - 0.6 * std::sin(M_PI * s);
    const double eye_height = 2.4 + 0.4 * std::sin(M_PI * s);
    const glm::dvec3 eye(centre.x + radius * std::sin(azimuth), centre.y - radius * std::cos(azimuth), eye_height);
    // A 16:9 frame needs the wider field to hold the whole 8 m height at about 10.5 m.
    const glm::dvec3 target(centre.x + 1.0 * (s - 0.5), centre.y, centre.z - 0.3);
    Camera c = look_at_camera("path_" + zero_padded(i, 3), width, height, 74.0, eye, target, {0, 0, 1});
    c.image = "path/" + c.name + ".png";
    cameras.push_back(std::move(c));
  }
  return cameras;
}

std::vector<Camera> capture_orbit_cameras(const ProceduralScene& scene, int count, int width, int height) {
  std::vector<Camera> cameras;
  const glm::dvec3 centre(scene.look_target);
  for (int i = 0; i < count; ++i) {
    const double s = double(i) / double(count);
    const double azimuth = 70.0 * std::sin(2.0 * M_PI * s) * kDegree;
    const double elevation = (-13.0 - 25.0 * std::cos(2.0 * M_PI * s)) * kDegree;
    double distance = 10.0;
    if (elevation < 0.0) distance = std::min(distance, (centre.z - 0.4) / -std::sin(elevation));
    const glm::dvec3 dir(std::cos(elevation) * std::sin(azimuth), -std::cos(elevation) * std::cos(azimuth),
                         std::sin(elevation));
    Camera c = look_at_camera("orbit_" + zero_padded(i, 3), width, height, 74.0, centre + distance * dir, centre,
                              {0, 0, 1});
    c.image = "orbit/" + c.name + ".png";
    cameras.push_back(std::move(c));
  }
  return cameras;
}

Image trace_view(const ProceduralScene& scene, const RayScene& rays, const Camera& camera,
                  int samples_per_pixel, RenderStats* stats, float sun_scale) {
  const int spp = std::max(samples_per_pixel, 1);
  int columns = 1, rows = 1;
  strata(spp, &columns, &rows);
  // sun_radiance * 1 is sun_radiance exactly: the nominal light renders what it always did.
  const TileRenderer renderer{scene, rays, camera, spp, columns, rows, name_seed(camera.name),
                              glm::mat3(glm::transpose(camera.R)), glm::vec3(camera.center()),
                              scene.sun_radiance * std::max(sun_scale, 0.f)};
  Image image(camera.width, camera.height, 3);
  const int tiles_x = (camera.width + kTile - 1) / kTile, tiles_y = (camera.height + kTile - 1) / kTile;
  std::atomic<uint64_t> primary{0}, shadow{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y, 1), [&](const tbb::blocked_range<int>& r) {
    uint64_t p = 0, s = 0;
    for (int tile = r.begin(); tile < r.end(); ++tile) {
      const int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
      renderer.render(x0, y0, std::min(x0 + kTile, camera.width), std::min(y0 + kTile, camera.height),
                      &image, &p, &s);
    }
    primary += p;
    shadow += s;
  });
  if (stats) {
    stats->primary_rays += primary;
    stats->shadow_rays += shadow;
  }
  return image;
}

Result<Capture> capture_scene(const CaptureOptions& options, const ProgressFn& progress) {
  MACHTEX_RETURN_IF_ERROR(validate(options));
  const auto start = std::chrono::steady_clock::now();
  Capture cap;
  cap.options = options;
  cap.scene = build_scene(options.scene);
  auto rays = RayScene::build(cap.scene.geometry);
  if (!rays) return Status(rays.status()).prefix(std::string("scene ") + cap.scene.name);
  cap.photo_cameras = capture_photo_cameras(cap.scene, options.photo_count, options.photo_width, options.photo_height);
  cap.path_cameras = capture_path_cameras(cap.scene, options.frame_count, options.frame_width, options.frame_height);
  cap.orbit_cameras = capture_orbit_cameras(cap.scene, options.orbit_count, options.frame_width, options.frame_height);

  const size_t total = cap.photo_cameras.size() + cap.path_cameras.size() + cap.orbit_cameras.size();
  size_t done = 0;
  auto step = [&]() -> Status {
    if (progress && !progress("capture", float(done) / float(total)))
      return Status::error("capture cancelled");
    return Status::ok();
  };
  MACHTEX_RETURN_IF_ERROR(step());
  for (size_t i = 0; i < cap.photo_cameras.size(); ++i) {
    const float sun_scale = photo_sun_scale(cap.scene, int(i));
    cap.photo_sun_scales.push_back(sun_scale);
    cap.photos.push_back(trace_view(cap.scene, *rays, cap.photo_cameras[i], options.samples_per_pixel, &cap.stats,
                                    sun_scale));
    ++done;
    MACHTEX_RETURN_IF_ERROR(step());
  }
  for (const Camera& c : cap.path_cameras) {
    cap.path_frames.push_back(trace_view(cap.scene, *rays, c, options.samples_per_pixel, &cap.stats));
    ++done;
    MACHTEX_RETURN_IF_ERROR(step());
  }
  for (const Camera& c : cap.orbit_cameras) {
    cap.orbit_frames.push_back(trace_view(cap.scene, *rays, c, options.samples_per_pixel, &cap.stats));
    ++done;
    MACHTEX_RETURN_IF_ERROR(step());
  }
  cap.seconds = seconds_since(start);
  return cap;
}

Status write_capture(const Capture& cap, const std::string& dir) {
  if (cap.photos.size() != cap.photo_cameras.size() || cap.path_frames.size() != cap.path_cameras.size() ||
      cap.orbit_frames.size() != cap.orbit_cameras.size())
    return Status::error(dir + ": the capture's images and cameras disagree in number");
  const bool orbit = !cap.orbit_cameras.empty();
  WriteLog log;
  auto fail = [&](Status s) {
    log.roll_back();
    return s;
  };
  for (const std::string& folder : {dir, join_path(dir, "photos"), join_path(dir, "path"), join_path(dir, "orbit")}) {
    if (!orbit && folder == join_path(dir, "orbit")) continue;
    Status s = make_folder(folder, &log);
    if (!s) return fail(s);
  }

  // The images, in parallel: PNG encoding is a good part of the cost.
  struct Job {
    const Image* image;
    std::string path;
  };
  std::vector<Job> jobs;
  for (size_t i = 0; i < cap.photos.size(); ++i) jobs.push_back({&cap.photos[i], join_path(dir, cap.photo_cameras[i].image)});
  for (size_t i = 0; i < cap.path_frames.size(); ++i)
    jobs.push_back({&cap.path_frames[i], join_path(dir, cap.path_cameras[i].image)});
  for (size_t i = 0; i < cap.orbit_frames.size(); ++i)
    jobs.push_back({&cap.orbit_frames[i], join_path(dir, cap.orbit_cameras[i].image)});
  std::vector<Status> statuses(jobs.size());
  tbb::parallel_for(size_t(0), jobs.size(), [&](size_t i) {
    statuses[i] = write_image_linear(jobs[i].path, *jobs[i].image);
    if (statuses[i]) log.add_file(jobs[i].path);
  });
  for (const Status& s : statuses)
    if (!s) return fail(s);

  const std::string proxy_path = join_path(dir, "proxy.obj");
  if (Status s = write_obj(proxy_path, cap.scene.proxy); !s) return fail(s);
  log.add_file(proxy_path);

  nlohmann::json j;
  j["scene"] = cap.scene.name;
  j["light"] = {{"to_sun", vec3_json(cap.scene.to_sun)},
                {"sun_radiance", vec3_json(cap.scene.sun_radiance)},
                {"ambient", vec3_json(cap.scene.ambient)},
                {"sky_horizon", vec3_json(cap.scene.sky_horizon)},
                {"sky_zenith", vec3_json(cap.scene.sky_zenith)},
                {"model", "lambertian, directional sun with shadow rays, constant ambient, linear light"}};
  // Only the scenes that have them say more, so the other scenes' files stay as they were.
  if (cap.scene.specular_strength > 0.f) {
    nlohmann::json materials = nlohmann::json::array();
    for (uint32_t m = 0; m < kMaterialCount; ++m)
      if (cap.scene.specular_materials & (1u << m)) materials.push_back(material_name(m));
    j["light"]["model"] =
        "lambertian plus a Blinn-Phong lobe seen from each image's eye, directional sun with shadow rays, "
        "constant ambient, linear light";
    j["light"]["specular"] = {{"strength", cap.scene.specular_strength},
                              {"exponent", cap.scene.specular_exponent},
                              {"materials", materials}};
  }
  if (!cap.scene.photo_sun_scales.empty()) {
    nlohmann::json scales = nlohmann::json::array();
    for (size_t i = 0; i < cap.photo_cameras.size(); ++i)
      scales.push_back({{"camera", cap.photo_cameras[i].name},
                        {"sun_scale", i < cap.photo_sun_scales.size() ? cap.photo_sun_scales[i] : 1.f}});
    j["photo_sun_scales"] = scales;
    j["light"]["sun_scale"] = {
        {"cycle", cap.scene.photo_sun_scales},
        {"rule", "photo i is lit by sun_radiance * cycle[i % cycle length], ground-truth frames by sun_radiance"}};
  }
  if (cap.scene.photo_layout == PhotoLayout::street_and_upper_floors) j["photo_layout"] = "street_and_upper_floors";
  const FacadeDimensions& d = cap.scene.dimensions;
  j["facade"] = {{"min", {d.min_x, 0.0, d.min_z}}, {"max", {d.max_x, 0.0, d.max_z}},
                 {"recess_depth", d.recess_depth}, {"pilaster_depth", d.pilaster_depth},
                 {"cornice_depth", d.cornice_depth}, {"balcony_depth", d.balcony_depth}};
  j["photos"] = cap.photo_cameras.size();
  j["photo_size"] = {cap.options.photo_width, cap.options.photo_height};
  j["frames"] = cap.path_cameras.size();
  j["frame_size"] = {cap.options.frame_width, cap.options.frame_height};
  j["samples_per_pixel"] = cap.options.samples_per_pixel;
  j["triangles"] = cap.scene.geometry.triangle_count();
  j["proxy"] = "proxy.obj";
  j["cameras"] = "cameras.json";
  j["path_cameras"] = "path/cameras.json";
  if (orbit) {
    j["orbit_frames"] = cap.orbit_cameras.size();
    j["orbit_cameras"] = "orbit/cameras.json";
  }
  const std::string scene_path = join_path(dir, "scene.json");
  if (Status s = write_file_atomically(scene_path, j.dump(2) + "\n"); !s) return fail(s);
  log.add_file(scene_path);

  // Camera files last: whoever finds one can rely on its images being in place.
  auto with_paths = [&](std::vector<Camera> cams) {
    for (Camera& c : cams) c.image = join_path(dir, c.image);
    return cams;
  };
  const std::string path_cameras = join_path(dir, "path/cameras.json");
  if (Status s = write_camera_json(path_cameras, with_paths(cap.path_cameras)); !s) return fail(s);
  log.add_file(path_cameras);
  if (orbit) {
    const std::string orbit_cameras = join_path(dir, "orbit/cameras.json");
    if (Status s = write_camera_json(orbit_cameras, with_paths(cap.orbit_cameras)); !s) return fail(s);
    log.add_file(orbit_cameras);
  }
  const std::string photo_cameras = join_path(dir, "cameras.json");
  if (Status s = write_camera_json(photo_cameras, with_paths(cap.photo_cameras)); !s) return fail(s);
  return Status::ok();
}

Status parse_image_size(const std::string& text, int* width, int* height) {
  auto bad = [&] { return Status::error("bad image size '" + text + "' (expected WIDTHxHEIGHT, e.g. 1024x768)"); };
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) return bad();
  auto parse = [](const std::string& s, int* out) {
    if (s.empty() || s.size() > 6) return false;
    for (char c : s)
      if (c < '0' || c > '9') return false;
    *out = std::stoi(s);
    return true;
  };
  int w = 0, h = 0;
  if (!parse(text.substr(0, x), &w) || !parse(text.substr(x + 1), &h)) return bad();
  if (w < 1 || h < 1 || w > 16384 || h > 16384) return bad();
  *width = w;
  *height = h;
  return Status::ok();
}

}  // namespace machtex
