#include "bake/cameras/formats.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "bake/cameras/detail/text_lines.h"
#include "runtime/file_util.h"
#include "runtime/io/image_io.h"

namespace machtex {

namespace fs = std::filesystem;

namespace {

// --- small helpers -----------------------------------------------------------------------

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// A camera name from an image path: the path without its extension, '/' and '\' as '_'.
std::string name_from_image(const std::string& image) {
  std::string s = fs::path(image).replace_extension().generic_string();
  while (!s.empty() && (s[0] == '.' || s[0] == '/')) s.erase(0, 1);
  for (char& c : s)
    if (c == '/' || c == '\\') c = '_';
  return s.empty() ? image : s;
}

// Rotation from a unit quaternion (Hamilton, w first: COLMAP's and Eigen's convention).
glm::dmat3 rotation_from_quaternion(double w, double x, double y, double z) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  glm::dmat3 R;  // R[col][row]
  R[0][0] = 1 - 2 * (y * y + z * z), R[1][0] = 2 * (x * y - z * w), R[2][0] = 2 * (x * z + y * w);
  R[0][1] = 2 * (x * y + z * w), R[1][1] = 1 - 2 * (x * x + z * z), R[2][1] = 2 * (y * z - x * w);
  R[0][2] = 2 * (x * z - y * w), R[1][2] = 2 * (y * z + x * w), R[2][2] = 1 - 2 * (x * x + y * y);
  return R;
}

// The unit quaternion (w >= 0) of a rotation (Shepperd's method: the largest diagonal term).
void quaternion_from_rotation(const glm::dmat3& R, double q[4]) {
  auto m = [&](int r, int c) { return R[c][r]; };
  const double tr = m(0, 0) + m(1, 1) + m(2, 2);
  double w, x, y, z;
  if (tr > 0) {
    const double s = 2 * std::sqrt(1 + tr);
    w = 0.25 * s, x = (m(2, 1) - m(1, 2)) / s, y = (m(0, 2) - m(2, 0)) / s, z = (m(1, 0) - m(0, 1)) / s;
  } else if (m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2)) {
    const double s = 2 * std::sqrt(1 + m(0, 0) - m(1, 1) - m(2, 2));
    w = (m(2, 1) - m(1, 2)) / s, x = 0.25 * s, y = (m(0, 1) + m(1, 0)) / s, z = (m(0, 2) + m(2, 0)) / s;
  } else if (m(1, 1) > m(2, 2)) {
    const double s = 2 * std::sqrt(1 + m(1, 1) - m(0, 0) - m(2, 2));
    w = (m(0, 2) - m(2, 0)) / s, x = (m(0, 1) + m(1, 0)) / s, y = 0.25 * s, z = (m(1, 2) + m(2, 1)) / s;
  } else {
    const double s = 2 * std::sqrt(1 + m(2, 2) - m(0, 0) - m(1, 1));
    w = (m(1, 0) - m(0, 1)) / s, x = (m(0, 2) + m(2, 0)) / s, y = (m(1, 2) + m(2, 1)) / s, z = 0.25 * s;
  }
  const double sign = w < 0 ? -1 : 1;
  q[0] = sign * w, q[1] = sign * x, q[2] = sign * y, q[3] = sign * z;
}

const glm::dmat3 kFlipYZ(glm::dvec3(1, 0, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, -1));

// --- COLMAP ------------------------------------------------------------------------------

struct ColmapModel {
  int id;
  const char* name;
  int params;
};
constexpr ColmapModel kColmapModels[] = {
    {0, "SIMPLE_PINHOLE", 3}, {1, "PINHOLE", 4}, {2, "SIMPLE_RADIAL", 4}, {3, "RADIAL", 5},
    {4, "OPENCV", 8},         {6, "FULL_OPENCV", 12},
};
// Models COLMAP has that machtex's camera cannot express (fisheye, FOV, thin prism).
constexpr const char* kUnsupportedColmapModels[] = {
    "OPENCV_FISHEYE", "FOV", "SIMPLE_RADIAL_FISHEYE", "RADIAL_FISHEYE", "THIN_PRISM_FISHEYE"};

const ColmapModel* colmap_model(const std::string& name) {
  for (const ColmapModel& m : kColmapModels)
    if (name == m.name) return &m;
  return nullptr;
}
const ColmapModel* colmap_model(int id) {
  for (const ColmapModel& m : kColmapModels)
    if (id == m.id) return &m;
  return nullptr;
}

// Intrinsics of a COLMAP camera.
struct Intrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Distortion distortion;
};

Intrinsics colmap_intrinsics(const ColmapModel& m, int width, int height, const std::vector<double>& p) {
  Intrinsics in;
  in.width = width, in.height = height;
  switch (m.id) {
    case 0: in.fx = in.fy = p[0], in.cx = p[1], in.cy = p[2]; break;
    case 1: in.fx = p[0], in.fy = p[1], in.cx = p[2], in.cy = p[3]; break;
    case 2: in.fx = in.fy = p[0], in.cx = p[1], in.cy = p[2], in.distortion.k1 = p[3]; break;
    case 3:
      in.fx = in.fy = p[0], in.cx = p[1], in.cy = p[2], in.distortion.k1 = p[3], in.distortion.k2 = p[4];
      break;
    default:  // OPENCV, FULL_OPENCV
      in.fx = p[0], in.fy = p[1], in.cx = p[2], in.cy = p[3];
      in.distortion.k1 = p[4], in.distortion.k2 = p[5], in.distortion.p1 = p[6], in.distortion.p2 = p[7];
      if (m.id == 6) {
        in.distortion.k3 = p[8], in.distortion.k4 = p[9], in.distortion.k5 = p[10], in.distortion.k6 = p[11];
      }
  }
  return in;
}

// The smallest COLMAP model that expresses a machtex camera, and its parameters.
Status colmap_model_for(const Camera& c, std::string* model, std::vector<double>* params) {
  if (c.skew != 0) return Status::error("camera '" + c.name + "' has skew, which COLMAP cannot store");
  const Distortion& d = c.distortion;
  const bool rational = d.k3 != 0 || d.k4 != 0 || d.k5 != 0 || d.k6 != 0;
  const bool tangential = d.p1 != 0 || d.p2 != 0;
  if (rational) {
    *model = "FULL_OPENCV";
    *params = {c.fx, c.fy, c.cx, c.cy, d.k1, d.k2, d.p1, d.p2, d.k3, d.k4, d.k5, d.k6};
  } else if (tangential || (c.fx != c.fy && (d.k1 != 0 || d.k2 != 0))) {
    *model = "OPENCV";
    *params = {c.fx, c.fy, c.cx, c.cy, d.k1, d.k2, d.p1, d.p2};
  } else if (c.fx != c.fy) {
    *model = "PINHOLE";
    *params = {c.fx, c.fy, c.cx, c.cy};
  } else if (d.k2 != 0) {
    *model = "RADIAL";
    *params = {c.fx, c.cx, c.cy, d.k1, d.k2};
  } else if (d.k1 != 0) {
    *model = "SIMPLE_RADIAL";
    *params = {c.fx, c.cx, c.cy, d.k1};
  } else {
    *model = "SIMPLE_PINHOLE";
    *params = {c.fx, c.cx, c.cy};
  }
  return Status::ok();
}

// The folder the model's image names are relative to: `root` when given, else the first of the
// model folder, its parent's and grandparent's `images/` folders that holds the first image.
std::string colmap_image_root(const fs::path& model, const std::string& root, const std::string& first_image) {
  if (!root.empty()) return root;
  std::error_code ec;
  for (fs::path dir : {model / "images", model.parent_path() / "images", model.parent_path().parent_path() / "images", model})
    if (!first_image.empty() && fs::exists(dir / first_image, ec)) return dir.string();
  return model.string();
}

// Photos that share one set of intrinsics (a COLMAP camera, the top-level size of a
// transforms.json) must share their size: the intrinsics are in pixels of that size. Reads the
// headers of the group's photos that exist (a missing one is the photo loader's error).
Status check_shared_size(const std::string& file, const std::string& group,
                         const std::vector<const Camera*>& members) {
  if (members.size() < 2) return Status::ok();
  int w0 = 0, h0 = 0;
  const Camera* first = nullptr;
  for (const Camera* c : members) {
    std::error_code ec;
    if (!fs::exists(c->image, ec)) continue;
    int w = 0, h = 0;
    if (!read_image_size(c->image, &w, &h)) continue;
    if (!first) {
      first = c, w0 = w, h0 = h;
      continue;
    }
    if (w != w0 || h != h0)
      return Status::error(file + ": mixed image sizes under " + group + ": " + fs::path(first->image).filename().string() +
                           " is " + std::to_string(w0) + "x" + std::to_string(h0) + " but " +
                           fs::path(c->image).filename().string() + " is " + std::to_string(w) + "x" + std::to_string(h) +
                           " (give each image size its own camera)");
  }
  return Status::ok();
}

struct ColmapImage {
  std::string name;
  int camera_id = 0;
  double q[4] = {1, 0, 0, 0};
  double t[3] = {0, 0, 0};
};

Result<std::vector<Camera>> assemble_colmap(const fs::path& folder, const std::string& image_root,
                                            const std::map<int, Intrinsics>& intrinsics,
                                            const std::vector<ColmapImage>& images, const std::string& images_file) {
  std::vector<Camera> out;
  const std::string root = colmap_image_root(folder, image_root, images.empty() ? "" : images.front().name);
  for (const ColmapImage& im : images) {
    auto it = intrinsics.find(im.camera_id);
    if (it == intrinsics.end())
      return Status::error(images_file + ": image '" + im.name + "' names camera " + std::to_string(im.camera_id) +
                           ", which the cameras file does not have");
    const Intrinsics& in = it->second;
    Camera c;
    c.name = name_from_image(im.name);
    c.image = (fs::path(root) / im.name).string();
    c.width = in.width, c.height = in.height;
    c.fx = in.fx, c.fy = in.fy, c.cx = in.cx, c.cy = in.cy;
    c.distortion = in.distortion;
    c.R = rotation_from_quaternion(im.q[0], im.q[1], im.q[2], im.q[3]);
    c.t = {im.t[0], im.t[1], im.t[2]};
    Status s = validate(c);
    if (!s) return Status::error(images_file + ": " + s.message());
    out.push_back(std::move(c));
  }
  if (out.empty()) return Status::error(images_file + ": no registered images");
  std::map<int, std::vector<const Camera*>> shared;
  for (size_t i = 0; i < images.size(); ++i) shared[images[i].camera_id].push_back(&out[i]);
  for (const auto& [id, members] : shared)
    MACHTEX_RETURN_IF_ERROR(check_shared_size(images_file, "camera " + std::to_string(id), members));
  return out;
}

// Lines of a text file without comments ('#') and, unless keep_empty, without blank lines.
Result<std::vector<std::pair<int, std::string>>> text_lines(const std::string& path, bool keep_empty) {
  auto text = read_text_file(path);
  if (!text) return Status::error(path + ": cannot open");
  return detail::text_lines(*text, keep_empty, true);
}

Result<std::vector<Camera>> read_colmap_text(const fs::path& folder, const std::string& image_root) {
  const std::string cameras_file = (folder / "cameras.txt").string(), images_file = (folder / "images.txt").string();
  auto clines = text_lines(cameras_file, false);
  if (!clines) return clines.status();
  std::map<int, Intrinsics> intrinsics;
  for (const auto& [n, line] : *clines) {
    std::istringstream in(line);
    int id = 0, width = 0, height = 0;
    std::string model;
    const std::string where = cameras_file + ":" + std::to_string(n) + ": ";
    if (!(in >> id >> model >> width >> height)) return Status::error(where + "expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS");
    const ColmapModel* m = colmap_model(model);
    if (!m) {
      for (const char* u : kUnsupportedColmapModels)
        if (model == u) return Status::error(where + "camera model " + model + " is not supported (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV)");
      return Status::error(where + "unknown camera model '" + model + "'");
    }
    std::vector<double> p(size_t(m->params));
    for (double& v : p)
      if (!(in >> v)) return Status::error(where + model + " needs " + std::to_string(m->params) + " parameters");
    double extra;
    if (in >> extra) return Status::error(where + model + " takes " + std::to_string(m->params) + " parameters, got more");
    if (width <= 0 || height <= 0) return Status::error(where + "image size must be positive");
    intrinsics[id] = colmap_intrinsics(*m, width, height, p);
  }
  auto ilines = text_lines(images_file, true);
  if (!ilines) return ilines.status();
  std::vector<ColmapImage> images;
  // Each image is two lines: its pose, then its 2D points (possibly empty).
  for (size_t i = 0; i < ilines->size(); ++i) {
    const auto& [n, line] = (*ilines)[i];
    if (line.find_first_not_of(" \t") == std::string::npos) continue;  // a stray blank line
    std::istringstream in(line);
    ColmapImage im;
    int image_id = 0;
    if (!(in >> image_id >> im.q[0] >> im.q[1] >> im.q[2] >> im.q[3] >> im.t[0] >> im.t[1] >> im.t[2] >> im.camera_id >> im.name))
      return Status::error(images_file + ":" + std::to_string(n) + ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    images.push_back(im);
    ++i;  // the points line
  }
  return assemble_colmap(folder, image_root, intrinsics, images, images_file);
}

// Binary reading with bounds checks.
struct Reader {
  std::vector<uint8_t> bytes;
  size_t at = 0;
  bool ok = true;
  template <class T>
  T get() {
    T v{};
    if (at + sizeof(T) > bytes.size()) {
      ok = false;
      return v;
    }
    std::memcpy(&v, bytes.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  std::string get_string() {
    std::string s;
    while (at < bytes.size() && bytes[at] != 0) s += char(bytes[at++]);
    if (at >= bytes.size()) ok = false;
    ++at;
    return s;
  }
};

Result<std::vector<Camera>> read_colmap_binary(const fs::path& folder, const std::string& image_root) {
  const std::string cameras_file = (folder / "cameras.bin").string(), images_file = (folder / "images.bin").string();
  auto cb = read_file(cameras_file);
  if (!cb) return cb.status();
  Reader r{std::move(*cb)};
  const uint64_t count = r.get<uint64_t>();
  if (!r.ok || count > r.bytes.size() / 24) return Status::error(cameras_file + ": corrupt camera count");
  std::map<int, Intrinsics> intrinsics;
  for (uint64_t i = 0; i < count; ++i) {
    const int id = r.get<int32_t>(), model_id = r.get<int32_t>();
    const uint64_t width = r.get<uint64_t>(), height = r.get<uint64_t>();
    if (!r.ok) return Status::error(cameras_file + ": truncated at camera " + std::to_string(i));
    const ColmapModel* m = colmap_model(model_id);
    if (!m) return Status::error(cameras_file + ": camera " + std::to_string(id) + " has camera model id " + std::to_string(model_id) + ", which is not supported (supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV)");
    std::vector<double> p(size_t(m->params));
    for (double& v : p) v = r.get<double>();
    if (!r.ok) return Status::error(cameras_file + ": truncated at camera " + std::to_string(id));
    if (width == 0 || height == 0 || width > (1u << 20) || height > (1u << 20))
      return Status::error(cameras_file + ": camera " + std::to_string(id) + " has an implausible image size");
    intrinsics[id] = colmap_intrinsics(*m, int(width), int(height), p);
  }
  auto ib = read_file(images_file);
  if (!ib) return ib.status();
  Reader q{std::move(*ib)};
  const uint64_t n_images = q.get<uint64_t>();
  if (!q.ok || n_images > q.bytes.size() / 64) return Status::error(images_file + ": corrupt image count");
  std::vector<ColmapImage> images;
  for (uint64_t i = 0; i < n_images; ++i) {
    ColmapImage im;
    q.get<uint32_t>();  // image id
    for (double& v : im.q) v = q.get<double>();
    for (double& v : im.t) v = q.get<double>();
    im.camera_id = int(q.get<uint32_t>());
    im.name = q.get_string();
    const uint64_t points = q.get<uint64_t>();
    if (!q.ok || points > (q.bytes.size() - q.at) / 24) return Status::error(images_file + ": truncated at image " + std::to_string(i));
    q.at += points * 24;  // x, y (double) and point3D id (int64) per point
    images.push_back(im);
  }
  return assemble_colmap(folder, image_root, intrinsics, images, images_file);
}

}  // namespace

Result<std::vector<Camera>> read_colmap(const std::string& path, const std::string& image_root) {
  std::error_code ec;
  fs::path folder = fs::is_directory(path, ec) ? fs::path(path) : fs::path(path).parent_path();
  if (folder.empty()) folder = ".";
  if (fs::exists(folder / "cameras.txt", ec) && fs::exists(folder / "images.txt", ec))
    return read_colmap_text(folder, image_root);
  if (fs::exists(folder / "cameras.bin", ec) && fs::exists(folder / "images.bin", ec))
    return read_colmap_binary(folder, image_root);
  return Status::error(folder.string() + ": no COLMAP model here (cameras.txt + images.txt or cameras.bin + images.bin)");
}

Status write_colmap_text(const std::string& folder, const std::vector<Camera>& cameras) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  std::string cams = "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  std::string imgs = "# Image list with two lines of data per image:\n#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Camera& c = cameras[i];
    std::string model;
    std::vector<double> params;
    MACHTEX_RETURN_IF_ERROR(colmap_model_for(c, &model, &params));
    cams += std::to_string(i + 1) + " " + model + " " + std::to_string(c.width) + " " + std::to_string(c.height);
    for (double p : params) cams += " " + number(p);
    cams += "\n";
    double q[4];
    quaternion_from_rotation(c.R, q);
    const fs::path rel = fs::path(c.image).is_absolute() ? fs::path(c.image).lexically_relative(folder) : fs::path(c.image);
    imgs += std::to_string(i + 1);
    for (double v : q) imgs += " " + number(v);
    for (int k = 0; k < 3; ++k) imgs += " " + number(c.t[k]);
    imgs += " " + std::to_string(i + 1) + " " + rel.generic_string() + "\n\n";
  }
  MACHTEX_RETURN_IF_ERROR(write_file_atomically((fs::path(folder) / "cameras.txt").string(), cams));
  return write_file_atomically((fs::path(folder) / "images.txt").string(), imgs);
}

Result<std::vector<Camera>> read_nerf_transforms(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.status();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text->begin(), text->end());
  } catch (const std::exception& e) {
    return Status::error(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object() || !j.contains("frames") || !j["frames"].is_array())
    return Status::error(path + ": expected an object with a 'frames' array");
  const fs::path folder = fs::path(path).parent_path();
  std::vector<Camera> out;
  std::vector<size_t> top_level_size;  // frames whose size is the file's
  try {
    for (size_t i = 0; i < j["frames"].size(); ++i) {
      const nlohmann::json& f = j["frames"][i];
      const std::string where = path + ": frame " + std::to_string(i);
      // A key of the frame, else of the file.
      auto lookup = [&](const char* key) -> const nlohmann::json* {
        if (f.contains(key)) return &f[key];
        if (j.contains(key)) return &j[key];
        return nullptr;
      };
      auto number_of = [&](const char* key, double* v) -> Status {
        const nlohmann::json* p = lookup(key);
        if (!p) return Status::error("absent");
        if (!p->is_number() || !std::isfinite(p->get<double>()))
          return Status::error(where + ": '" + key + "' must be a finite number");
        *v = p->get<double>();
        return Status::ok();
      };
      if (!f.contains("file_path") || !f["file_path"].is_string()) return Status::error(where + ": no 'file_path'");
      fs::path image = folder / f["file_path"].get<std::string>();
      std::error_code ec;
      if (!fs::exists(image, ec) && image.extension().empty())
        for (const char* ext : {".png", ".jpg", ".jpeg", ".exr"})
          if (fs::exists(fs::path(image.string() + ext), ec)) {
            image = image.string() + ext;
            break;
          }
      Camera c;
      c.name = name_from_image(f["file_path"].get<std::string>());
      c.image = image.lexically_normal().string();
      double w = 0, h = 0;
      if (!number_of("w", &w) || !number_of("h", &h)) {
        if (!fs::exists(image, ec)) return Status::error(where + ": image " + image.string() + " is missing (and 'w', 'h' are not given)");
        int iw, ih;
        MACHTEX_RETURN_IF_ERROR(read_image_size(image.string(), &iw, &ih));
        w = iw, h = ih;
      }
      c.width = int(w), c.height = int(h);
      double fx = 0, fy = 0, angle = 0;
      if (number_of("fl_x", &fx)) {
        if (!number_of("fl_y", &fy)) fy = fx;
      } else if (number_of("camera_angle_x", &angle)) {
        fx = 0.5 * w / std::tan(0.5 * angle);
        double angle_y;
        fy = number_of("camera_angle_y", &angle_y) ? 0.5 * h / std::tan(0.5 * angle_y) : fx;
      } else {
        return Status::error(where + ": no intrinsics ('fl_x' or 'camera_angle_x')");
      }
      c.fx = fx, c.fy = fy;
      if (!number_of("cx", &c.cx)) c.cx = 0.5 * w;
      if (!number_of("cy", &c.cy)) c.cy = 0.5 * h;
      for (auto [key, field] : {std::pair<const char*, double*>{"k1", &c.distortion.k1}, {"k2", &c.distortion.k2},
                                {"p1", &c.distortion.p1}, {"p2", &c.distortion.p2}}) {
        const nlohmann::json* p = lookup(key);
        if (p && !number_of(key, field)) return Status::error(where + ": '" + key + "' must be a finite number");
      }
      const nlohmann::json* m = lookup("transform_matrix");
      if (!m || !m->is_array() || m->size() < 3) return Status::error(where + ": 'transform_matrix' must be a 4x4 matrix");
      glm::dmat3 c2w_gl;
      glm::dvec3 centre;
      for (int r = 0; r < 3; ++r) {
        const nlohmann::json& row = (*m)[size_t(r)];
        if (!row.is_array() || row.size() != 4) return Status::error(where + ": 'transform_matrix' must be a 4x4 matrix");
        for (int k = 0; k < 4; ++k) {
          if (!row[size_t(k)].is_number()) return Status::error(where + ": 'transform_matrix' holds a non-number");
          const double v = row[size_t(k)].get<double>();
          if (k < 3) c2w_gl[k][r] = v;
          else centre[r] = v;
        }
      }
      // OpenGL camera axes (+y up, looking down -z) to machtex's (+y down, +z forward).
      const glm::dmat3 c2w = c2w_gl * kFlipYZ;
      c.R = glm::transpose(c2w);
      c.t = -(c.R * centre);
      Status s = validate(c);
      if (!s) return Status::error(where + ": " + s.message());
      if (!f.contains("w") && !f.contains("h") && j.contains("w") && j.contains("h")) top_level_size.push_back(out.size());
      out.push_back(std::move(c));
    }
  } catch (const std::exception& e) {
    return Status::error(path + ": " + e.what());
  }
  if (out.empty()) return Status::error(path + ": no frames");
  std::vector<const Camera*> shared;
  for (size_t i : top_level_size) shared.push_back(&out[i]);
  MACHTEX_RETURN_IF_ERROR(check_shared_size(path, "the file's 'w' and 'h'", shared));
  return out;
}

Status write_nerf_transforms(const std::string& path, const std::vector<Camera>& cameras) {
  nlohmann::json j;
  j["frames"] = nlohmann::json::array();
  const fs::path folder = fs::path(path).parent_path();
  for (const Camera& c : cameras) {
    const Distortion& d = c.distortion;
    if (c.skew != 0 || d.k3 != 0 || d.k4 != 0 || d.k5 != 0 || d.k6 != 0)
      return Status::error(path + ": camera '" + c.name + "' has skew or k3..k6, which transforms.json cannot store");
    nlohmann::json f;
    const fs::path image(c.image);
    f["file_path"] = (image.is_absolute() && !folder.empty() ? image.lexically_relative(fs::absolute(folder)) : image).generic_string();
    f["w"] = c.width, f["h"] = c.height;
    f["fl_x"] = c.fx, f["fl_y"] = c.fy, f["cx"] = c.cx, f["cy"] = c.cy;
    f["k1"] = d.k1, f["k2"] = d.k2, f["p1"] = d.p1, f["p2"] = d.p2;
    const glm::dmat3 c2w_gl = glm::transpose(c.R) * kFlipYZ;
    const glm::dvec3 centre = c.center();
    nlohmann::json m = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) m.push_back({c2w_gl[0][r], c2w_gl[1][r], c2w_gl[2][r], centre[r]});
    m.push_back({0.0, 0.0, 0.0, 1.0});
    f["transform_matrix"] = m;
    j["frames"].push_back(f);
  }
  if (!cameras.empty()) j["camera_angle_x"] = 2.0 * std::atan(0.5 * cameras[0].width / cameras[0].fx);
  if (!folder.empty()) MACHTEX_RETURN_IF_ERROR(make_directories(folder.string()));
  return write_file_atomically(path, j.dump(2) + "\n");
}

Result<std::vector<Camera>> read_bundler(const std::string& path, const std::string& list, size_t* skipped) {
  std::error_code ec;
  std::string list_path = list;
  if (list_path.empty()) {
    const fs::path here = fs::path(path).parent_path() / "list.txt", up = fs::path(path).parent_path().parent_path() / "list.txt";
    list_path = fs::exists(here, ec) ? here.string() : up.string();
  }
  auto names = text_lines(list_path, false);
  if (!names) return Status::error(path + ": its image list: " + names.message());
  std::ifstream f(path);
  if (!f) return Status::error(path + ": cannot open");
  std::string header;
  std::getline(f, header);
  if (header.rfind("# Bundle file v0.3", 0) != 0) return Status::error(path + ": not a Bundler v0.3 file (first line '" + header + "')");
  size_t count = 0, points = 0;
  if (!(f >> count >> points)) return Status::error(path + ": expected the camera and point counts on line 2");
  if (count != names->size())
    return Status::error(path + ": " + std::to_string(count) + " cameras but " + list_path + " lists " +
                         std::to_string(names->size()) + " images");
  const fs::path list_folder = fs::path(list_path).parent_path();
  std::vector<Camera> out;
  size_t unused = 0;
  for (size_t i = 0; i < count; ++i) {
    double focal, k1, k2, r[9], t[3];
    f >> focal >> k1 >> k2;
    for (double& v : r) f >> v;
    for (double& v : t) f >> v;
    if (!f) return Status::error(path + ": camera " + std::to_string(i) + " is truncated or not numeric");
    if (focal == 0) {
      ++unused;
      continue;
    }
    std::istringstream line((*names)[i].second);
    std::string image;
    line >> image;
    Camera c;
    c.name = name_from_image(image);
    c.image = (list_folder / image).lexically_normal().string();
    MACHTEX_RETURN_IF_ERROR(read_image_size(c.image, &c.width, &c.height));
    c.fx = c.fy = focal;
    c.cx = 0.5 * c.width, c.cy = 0.5 * c.height;
    c.distortion.k1 = k1, c.distortion.k2 = k2;
    glm::dmat3 Rb;
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) Rb[col][row] = r[3 * row + col];
    // Bundler's camera looks down -z with +y up: flip y and z into machtex's axes.
    c.R = kFlipYZ * Rb;
    c.t = kFlipYZ * glm::dvec3(t[0], t[1], t[2]);
    Status s = validate(c);
    if (!s) return Status::error(path + ": camera " + std::to_string(i) + ": " + s.message());
    out.push_back(std::move(c));
  }
  if (skipped) *skipped = unused;
  if (out.empty()) return Status::error(path + ": no registered cameras");
  return out;
}

Status write_bundler(const std::string& path, const std::vector<Camera>& cameras) {
  std::string out = "# Bundle file v0.3\n" + std::to_string(cameras.size()) + " 0\n";
  std::string list;
  const fs::path folder = fs::path(path).parent_path();
  for (const Camera& c : cameras) {
    const Distortion& d = c.distortion;
    if (c.fx != c.fy || c.skew != 0 || std::abs(c.cx - 0.5 * c.width) > 1e-9 || std::abs(c.cy - 0.5 * c.height) > 1e-9 ||
        d.p1 != 0 || d.p2 != 0 || d.k3 != 0 || d.k4 != 0 || d.k5 != 0 || d.k6 != 0)
      return Status::error(path + ": camera '" + c.name +
                           "' needs fx = fy, a centred principal point, no skew and only k1, k2: Bundler cannot store it");
    out += number(c.fx) + " " + number(d.k1) + " " + number(d.k2) + "\n";
    const glm::dmat3 Rb = kFlipYZ * c.R;
    const glm::dvec3 tb = kFlipYZ * c.t;
    for (int row = 0; row < 3; ++row) out += number(Rb[0][row]) + " " + number(Rb[1][row]) + " " + number(Rb[2][row]) + "\n";
    out += number(tb.x) + " " + number(tb.y) + " " + number(tb.z) + "\n";
    const fs::path image(c.image);
    list += (image.is_absolute() && !folder.empty() ? image.lexically_relative(fs::absolute(folder)) : image).generic_string() + "\n";
  }
  if (!folder.empty()) MACHTEX_RETURN_IF_ERROR(make_directories(folder.string()));
  MACHTEX_RETURN_IF_ERROR(write_file_atomically(path, out));
  return write_file_atomically((folder / "list.txt").string(), list);
}

}  // namespace machtex
