// machtex hull --cameras C --images DIR [--masks DIR | --silhouette-threshold T] [--dilate R]
//   [--erode R] [--views LIST.txt] [--resolution N] [--min-views K] [--box x0 y0 z0 x1 y1 z1]
//   --out hull.obj|hull.vdb [--json FILE]
//
// The visual hull of the views' silhouettes (geometry/visual_hull.h), then its check: the hull
// mesh drawn into every view (the rasteriser's proxy mask) against that view's silhouette, as
// intersection over union. Writes the silhouettes and overlays to <out folder>/<out stem>_iou/.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include "bake/cameras/import.h"
#include "bake/cli/bake_flags.h"
#include "bake/cli/commands.h"
#include "bake/silhouette.h"
#include "geometry/obj_io.h"
#include "geometry/visual_hull.h"
#include "runtime/file_util.h"
#include "runtime/io/image_io.h"
#include "runtime/rasterizer.h"
#include "runtime/timing.h"

namespace machtex::cli {

namespace {

namespace fs = std::filesystem;

struct HullArgs {
  std::string cameras, images, masks, views, out, json;
  std::string camera_format = "auto";
  float threshold = 0.19f;
  std::string channel = "max";
  int dilate = 10;
  int erode = 7;
  int resolution = 256;
  int min_views = 2;
  std::vector<float> box;
};

struct ViewCheck {
  std::string name;
  double iou = 0;
  size_t silhouette_pixels = 0;
  size_t hull_pixels = 0;
};

std::string file_name(const std::string& path) { return fs::path(path).filename().string(); }

// The names listed in a --views file (one per line; blank lines and '#' comments skipped), each
// matched to a camera by image file name, image stem or camera name. Keeps the file's order.
Result<std::vector<int>> select_views(const std::string& list, const std::vector<Camera>& cameras) {
  auto text = read_text_file(list);
  if (!text) return text.status();
  std::istringstream in(*text);
  std::string line;
  std::vector<int> chosen;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const size_t a = line.find_first_not_of(" \t\r"), b = line.find_last_not_of(" \t\r");
    if (a == std::string::npos) continue;
    const std::string name = line.substr(a, b - a + 1);
    int found = -1;
    for (size_t i = 0; i < cameras.size() && found < 0; ++i) {
      const std::string image = file_name(cameras[i].image);
      if (name == image || name == fs::path(image).stem().string() || name == cameras[i].name) found = int(i);
    }
    if (found < 0)
      return Status::error(list + ": line " + std::to_string(number) + ": no camera has the image '" + name + "'");
    if (std::find(chosen.begin(), chosen.end(), found) == chosen.end()) chosen.push_back(found);
  }
  if (chosen.empty()) return Status::error(list + ": names no views");
  return chosen;
}

// Silhouette (white on the darkened photo would hide the object; plain mask) and overlay: the
// photo's grey at half brightness, green where hull and silhouette agree, red where only the
// silhouette is (the hull misses it), blue where only the hull is (it overshoots).
Image overlay_image(const Image* photo, const std::vector<uint8_t>& silhouette, const std::vector<uint8_t>& hull,
                    int w, int h) {
  Image o(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t p = size_t(y) * w + x;
      float g = 0.f;
      if (photo) {
        const glm::vec3 c = photo->rgb(x, y);
        g = 0.5f * linear_to_srgb(std::clamp(luma709(c.x, c.y, c.z), 0.f, 1.f));
      }
      glm::vec3 v(g);
      const bool s = silhouette[p] != 0, m = hull[p] != 0;
      if (s && m) v = 0.45f * v + 0.55f * glm::vec3(0.15f, 0.85f, 0.2f);
      else if (s) v = glm::vec3(1.f, 0.1f, 0.1f);
      else if (m) v = glm::vec3(0.2f, 0.4f, 1.f);
      o.set_rgb(x, y, v);
    }
  return o;
}

nlohmann::json box_json(const Bounds3& b) {
  return {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}};
}

// The silhouette and carving options of the flags, checked.
Status hull_options(const HullArgs& args, SilhouetteOptions* so, HullOptions* ho) {
  so->threshold = args.threshold;
  so->dilate = args.dilate;
  so->erode = args.erode;
  if (args.channel == "max") so->channel = SilhouetteChannel::max;
  else if (args.channel == "luma") so->channel = SilhouetteChannel::luma;
  else return Status::error("--silhouette-channel must be max or luma, not '" + args.channel + "'");
  if (!(so->threshold >= 0.f && so->threshold < 1.f)) return Status::error("--silhouette-threshold must be in [0, 1)");
  if (so->dilate < 0) return Status::error("--dilate must not be negative");
  if (so->erode < 0) return Status::error("--erode must not be negative");
  if (args.resolution < 8 || args.resolution > 4096) return Status::error("--resolution must be in [8, 4096]");
  if (args.min_views < 1) return Status::error("--min-views must be at least 1");
  ho->resolution = args.resolution;
  ho->min_views = args.min_views;
  if (!args.box.empty()) {
    if (args.box.size() != 6) return Status::error("--box takes six numbers: x0 y0 z0 x1 y1 z1");
    ho->box.add({args.box[0], args.box[1], args.box[2]});
    ho->box.add({args.box[3], args.box[4], args.box[5]});
    if (!(args.box[0] < args.box[3] && args.box[1] < args.box[4] && args.box[2] < args.box[5]))
      return Status::error("--box: x0 < x1, y0 < y1 and z0 < z1 are required");
  }
  return Status::ok();
}

// The cameras (with --images) and the indices of the views to carve from (--views, or all).
Status hull_views(const HullArgs& args, std::vector<Camera>* cameras, std::vector<int>* chosen) {
  auto read = read_cameras(args.cameras, args.camera_format);
  if (!read) return read.status();
  if (read->empty()) return Status::error(args.cameras + ": no cameras");
  *cameras = std::move(*read);
  if (Status s = use_image_folder(args.images, cameras); !s) return s.prefix("--images");
  if (!args.views.empty()) {
    auto sel = select_views(args.views, *cameras);
    if (!sel) return sel.status();
    *chosen = std::move(*sel);
  } else {
    for (size_t i = 0; i < cameras->size(); ++i) chosen->push_back(int(i));
  }
  if (int(chosen->size()) < args.min_views)
    return Status::error(std::to_string(chosen->size()) + " views but --min-views is " + std::to_string(args.min_views));
  return Status::ok();
}

// One view's silhouette: its mask (--masks; the photo then only for the overlay), or its photo
// thresholded; `photo` receives the photo when there is one of the camera's size.
Status read_silhouette(const HullArgs& args, const SilhouetteOptions& so, const Camera& c, SilhouetteView* view,
                       Image* photo) {
  view->camera = c;
  if (c.image.empty()) return Status::error("camera '" + c.name + "' names no image");
  if (!args.masks.empty()) {
    auto m = read_silhouette_mask(join_path(args.masks, file_name(c.image)), c);
    if (!m) return m.status();
    view->inside = std::move(*m);
    auto p = read_image_linear(c.image, 3);  // for the overlays only; optional with masks
    if (p && p->width == c.width && p->height == c.height) *photo = std::move(*p);
    return Status::ok();
  }
  auto p = read_image_linear(c.image, 3);
  if (!p) return Status::error(p.message() + " (camera '" + c.name + "')");
  if (p->width != c.width || p->height != c.height)
    return Status::error(c.image + ": image is " + std::to_string(p->width) + "x" + std::to_string(p->height) +
                         " but camera '" + c.name + "' says " + std::to_string(c.width) + "x" +
                         std::to_string(c.height));
  view->inside = threshold_silhouette(*p, so);
  *photo = std::move(*p);
  return Status::ok();
}

// Reprojection check: the hull drawn into every view against its silhouette (IoU), and the
// overlay images of both.
std::vector<ViewCheck> check_reprojection(const Mesh& mesh, const std::vector<SilhouetteView>& views,
                                          const std::vector<Image>& photos, std::vector<Image>* overlays) {
  std::vector<ViewCheck> checks(views.size());
  overlays->assign(views.size(), Image());
  const std::vector<glm::vec2> uvs(mesh.positions.size(), glm::vec2(0.5f));
  MeshView mv{{mesh.positions.data(), mesh.positions.size()}, {uvs.data(), uvs.size()},
              {mesh.indices.data(), mesh.indices.size()}};
  ViewTexture texture;
  texture.width = texture.height = 1;
  texture.rgb = {1.f, 1.f, 1.f};
  texture.state = {ViewTexture::kSeen};
  texture.t_m_camera = {0};
  RenderOptions ro;
  ro.near_plane = 1e-4f;
  Frame frame;
  for (size_t i = 0; i < views.size(); ++i) {
    const Camera& c = views[i].camera;
    render_view(mv, texture, c, ro, &frame);
    size_t both = 0, either = 0, s = 0, m = 0;
    for (size_t p = 0; p < frame.proxy.size(); ++p) {
      const bool a = views[i].inside[p] != 0, b = frame.proxy[p] != 0;
      both += a && b;
      either += a || b;
      s += a;
      m += b;
    }
    checks[i] = {c.name, either ? double(both) / double(either) : 1.0, s, m};
    (*overlays)[i] =
        overlay_image(photos[i].empty() ? nullptr : &photos[i], views[i].inside, frame.proxy, c.width, c.height);
  }
  return checks;
}

struct IouSummary {
  double mean = 0, lo = 1, hi = 0;
};
IouSummary summarise(const std::vector<ViewCheck>& checks) {
  IouSummary u;
  for (const ViewCheck& v : checks) {
    u.mean += v.iou;
    u.lo = std::min(u.lo, v.iou);
    u.hi = std::max(u.hi, v.iou);
  }
  u.mean /= double(checks.size());
  return u;
}

// The --json report.
nlohmann::json hull_json(const HullArgs& args, const SilhouetteOptions& so, size_t camera_count, const VisualHull& hull,
                         const std::vector<ViewCheck>& checks, const std::string& iou_dir, double seconds) {
  const HullReport& r = hull.report;
  const IouSummary u = summarise(checks);
  nlohmann::json j;
  j["out"] = args.out;
  j["cameras"] = camera_count;
  j["views"] = checks.size();
  j["silhouettes"] = args.masks.empty()
                         ? nlohmann::json{{"source", "threshold"}, {"threshold", so.threshold},
                                          {"channel", args.channel}, {"dilate", so.dilate}, {"erode", so.erode}}
                         : nlohmann::json{{"source", "masks"}, {"folder", args.masks}};
  j["resolution"] = args.resolution;
  j["min_views"] = args.min_views;
  j["voxel_size"] = r.voxel_size;
  j["dims"] = {r.dims.x, r.dims.y, r.dims.z};
  j["carve_box"] = box_json(r.box);
  j["box"] = box_json(bounds(hull.mesh));
  j["occupied_voxels"] = r.occupied_voxels;
  j["triangles"] = r.triangles;
  j["hull_seconds"] = r.seconds;
  j["seconds"] = seconds;
  j["mean_iou"] = u.mean;
  j["min_iou"] = u.lo;
  j["max_iou"] = u.hi;
  j["overlays"] = iou_dir;
  nlohmann::json per = nlohmann::json::array();
  for (const ViewCheck& v : checks)
    per.push_back({{"name", v.name}, {"iou", v.iou}, {"silhouette_pixels", v.silhouette_pixels},
                   {"hull_pixels", v.hull_pixels}});
  j["per_view"] = per;
  return j;
}

// The overlays first (each renamed into place by the image writer), then the hull.
Status write_hull_outputs(const HullArgs& args, const VisualHull& hull, const std::vector<SilhouetteView>& views,
                          const std::vector<ViewCheck>& checks, const std::vector<Image>& overlays,
                          const std::string& iou_dir) {
  MACHTEX_RETURN_IF_ERROR(make_directories(iou_dir));
  for (size_t i = 0; i < views.size(); ++i) {
    MACHTEX_RETURN_IF_ERROR(write_image_raw8(join_path(iou_dir, checks[i].name + "_silhouette.png"),
                                             mask_image(views[i].inside, views[i].camera.width, views[i].camera.height)));
    MACHTEX_RETURN_IF_ERROR(write_image_raw8(join_path(iou_dir, checks[i].name + ".png"), overlays[i]));
  }
  return fs::path(args.out).extension() == ".vdb" ? write_hull_vdb(args.out, hull) : write_obj(args.out, hull.mesh);
}

void print_hull(const HullArgs& args, const VisualHull& hull, const std::vector<ViewCheck>& checks,
                const std::string& iou_dir, double seconds) {
  const HullReport& r = hull.report;
  const Bounds3 mb = bounds(hull.mesh);
  const IouSummary u = summarise(checks);
  std::printf("hull %s: %zu triangles from %zu views, %dx%dx%d voxels of %.4g mm, %zu occupied, %.2f s carving\n",
              args.out.c_str(), r.triangles, checks.size(), r.dims.x, r.dims.y, r.dims.z, r.voxel_size * 1e3,
              r.occupied_voxels, r.seconds);
  std::printf("box (%.6f %.6f %.6f) .. (%.6f %.6f %.6f)\n", mb.min.x, mb.min.y, mb.min.z, mb.max.x, mb.max.y,
              mb.max.z);
  std::printf("mean IoU %.3f (min %.3f, max %.3f) over %zu views:", u.mean, u.lo, u.hi, checks.size());
  for (const ViewCheck& v : checks) std::printf(" %s %.3f", v.name.c_str(), v.iou);
  std::printf("\noverlays in %s; %.2f s\n", iou_dir.c_str(), seconds);
}

Status run_hull(const HullArgs& args) {
  const auto start = Clock::now();
  const std::string ext = fs::path(args.out).extension().string();
  if (ext != ".obj" && ext != ".vdb") return Status::error("--out must end in .obj or .vdb, not '" + args.out + "'");
  SilhouetteOptions so;
  HullOptions ho;
  MACHTEX_RETURN_IF_ERROR(hull_options(args, &so, &ho));
  std::vector<Camera> cameras;
  std::vector<int> chosen;
  MACHTEX_RETURN_IF_ERROR(hull_views(args, &cameras, &chosen));

  // Silhouettes, in parallel.
  std::vector<SilhouetteView> views(chosen.size());
  std::vector<Image> photos(chosen.size());
  std::vector<Status> status(chosen.size());
  tbb::parallel_for(size_t(0), chosen.size(), [&](size_t i) {
    status[i] = read_silhouette(args, so, cameras[size_t(chosen[i])], &views[i], &photos[i]);
  });
  for (const Status& s : status) MACHTEX_RETURN_IF_ERROR(s);

  auto hull = carve_visual_hull(views, ho);
  if (!hull) return hull.status();
  std::vector<Image> overlays;
  const std::vector<ViewCheck> checks = check_reprojection(hull->mesh, views, photos, &overlays);
  const std::string iou_dir = join_path(parent_path(args.out), fs::path(args.out).stem().string() + "_iou");
  MACHTEX_RETURN_IF_ERROR(write_hull_outputs(args, *hull, views, checks, overlays, iou_dir));
  const double seconds = seconds_since(start);
  if (!args.json.empty())
    MACHTEX_RETURN_IF_ERROR(
        write_file_atomically(args.json, hull_json(args, so, cameras.size(), *hull, checks, iou_dir, seconds).dump(2) + "\n"));
  print_hull(args, *hull, checks, iou_dir, seconds);
  return Status::ok();
}

}  // namespace

void add_hull_command(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<HullArgs>();
  auto* cmd = app.add_subcommand(
      "hull",
      "Visual hull of the views' silhouettes (thresholded photos or masks), carved in a sparse "
      "OpenVDB level set and meshed; reprojected into every view and compared with its silhouette "
      "(IoU). Writes the hull (.obj mesh or .vdb level set grid 'hull') and, in <out stem>_iou/ "
      "beside it, every view's silhouette and an overlay (green: both, red: silhouette only, "
      "blue: hull only).");
  cmd->add_option("--cameras", args->cameras, "camera file or COLMAP model folder: project JSON, COLMAP, NeRF transforms.json, Bundler bundle.out, Middlebury *_par.txt")->required();
  cmd->add_option("--camera-format", args->camera_format, "auto | json | colmap | nerf | bundler | middlebury")
      ->capture_default_str();
  cmd->add_option("--images", args->images,
                  "folder of the photos (by the cameras' image file names); default: the camera file's paths");
  auto* masks = cmd->add_option("--masks", args->masks,
                                "folder of silhouette masks with the photos' file names (nonzero = object)");
  auto* threshold = cmd->add_option("--silhouette-threshold", args->threshold,
                                    "object where the photo's sRGB-encoded value in [0, 1] exceeds this")
                        ->capture_default_str();
  masks->excludes(threshold);
  cmd->add_option("--silhouette-channel", args->channel, "thresholded value: max (of R, G, B) or luma (Rec. 709)")
      ->capture_default_str();
  cmd->add_option("--dilate", args->dilate, "silhouette dilation, pixels (disc), before the erosion")
      ->capture_default_str();
  cmd->add_option("--erode", args->erode, "silhouette erosion, pixels (disc)")->capture_default_str();
  cmd->add_option("--views", args->views, "text file of the image names to use, one per line (default: all)");
  cmd->add_option("--resolution", args->resolution, "voxels along the longest side of the carving box")
      ->capture_default_str();
  cmd->add_option("--min-views", args->min_views, "points seen by fewer views are carved")->capture_default_str();
  cmd->add_option("--box", args->box, "carving box x0 y0 z0 x1 y1 z1, metres (default: found from the views)")
      ->expected(6);
  cmd->add_option("--out", args->out, "output hull: .obj mesh or .vdb level set")->required();
  cmd->add_option("--json", args->json, "also write the summary as JSON");
  cmd->callback([args, &ctx] { ctx.exit_code = report("hull", run_hull(*args)); });
}

}  // namespace machtex::cli
