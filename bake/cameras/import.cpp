#include "bake/cameras/import.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "bake/cameras/detail/text_lines.h"
#include "bake/cameras/formats.h"
#include "runtime/file_util.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex {

namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Non-empty lines with their 1-based numbers.
std::vector<std::pair<int, std::string>> content_lines(const std::string& text) {
  return detail::text_lines(text, false, false);
}

// A line holding a bare count and nothing else. A count too large for a long is no count (std::stol
// would throw on it).
bool parse_count(const std::string& line, long* count) {
  std::istringstream in(line);
  std::string token, extra;
  if (!(in >> token) || (in >> extra)) return false;
  if (token.empty() || !std::all_of(token.begin(), token.end(), [](char c) { return std::isdigit((unsigned char)c); }))
    return false;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), *count);
  return ec == std::errc() && end == token.data() + token.size();
}

// A Middlebury line -> camera (image size still 0).
Status parse_middlebury_line(const std::string& line, const std::string& folder, Camera* cam) {
  std::istringstream in(line);
  std::string name;
  in >> name;
  double v[21];
  for (int i = 0; i < 21; ++i) {
    std::string token;
    if (!(in >> token)) return Status::error("expected 21 numbers after the image name, found " + std::to_string(i));
    char* end = nullptr;
    v[i] = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(v[i]))
      return Status::error("number " + std::to_string(i + 1) + " ('" + token + "') is not a finite number");
  }
  std::string extra;
  if (in >> extra) return Status::error("more than 21 numbers after the image name");
  const double* k = v;
  const double* r = v + 9;
  const double* t = v + 18;
  if (std::fabs(k[6]) > 1e-9 || std::fabs(k[7]) > 1e-9 || std::fabs(k[8] - 1.0) > 1e-9)
    return Status::error("K's last row must be 0 0 1");
  if (std::fabs(k[3]) > 1e-9) return Status::error("K's k21 must be 0");
  cam->name = fs::path(name).stem().string();
  cam->image = join_path(folder, name);
  cam->fx = k[0];
  cam->skew = k[1];
  cam->cx = k[2] + 0.5;  // Middlebury: top-left pixel centre at (0, 0); machtex: (0.5, 0.5)
  cam->fy = k[4];
  cam->cy = k[5] + 0.5;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) cam->R[col][row] = r[3 * row + col];  // GLM: R[col][row]
  cam->t = glm::dvec3(t[0], t[1], t[2]);
  if (!(cam->fx > 0) || !(cam->fy > 0)) return Status::error("focal lengths k11 and k22 must be positive");
  const glm::dmat3 rtr = glm::transpose(cam->R) * cam->R;
  double worst = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) worst = std::max(worst, std::fabs(rtr[i][j] - (i == j ? 1.0 : 0.0)));
  if (worst > 1e-4 || glm::determinant(cam->R) < 0) {
    std::ostringstream os;
    os << "R is not a rotation (max |R^T R - I| = " << worst << ", det R = " << glm::determinant(cam->R) << ")";
    return Status::error(os.str());
  }
  return Status::ok();
}

}  // namespace

Result<std::vector<Camera>> read_middlebury_cameras(const std::string& par_path) {
  auto text = read_text_file(par_path);
  if (!text) return text.status();
  const auto lines = content_lines(*text);
  if (lines.empty()) return Status::error(par_path + ": empty file (expected a camera count)");
  long count = 0;
  if (!parse_count(lines[0].second, &count))
    return Status::error(par_path + ": line " + std::to_string(lines[0].first) +
                         ": expected the camera count, found '" + lines[0].second + "'");
  if (count == 0) return Status::error(par_path + ": the camera count is 0");
  if (long(lines.size()) - 1 != count)
    return Status::error(par_path + ": the first line says " + std::to_string(count) + " cameras but " +
                         std::to_string(lines.size() - 1) + " camera lines follow");
  const std::string folder = parent_path(par_path);
  std::vector<Camera> cameras(static_cast<size_t>(count));
  std::set<std::string> names;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const auto& [number, line] = lines[i + 1];
    const std::string where = par_path + ": line " + std::to_string(number);
    Camera& c = cameras[i];
    Status s = parse_middlebury_line(line, folder, &c);
    if (!s) return s.prefix(where);
    if (!names.insert(c.name).second) return Status::error(where + ": camera '" + c.name + "' appears twice");
    std::error_code ec;
    if (!fs::exists(c.image, ec)) return Status::error(where + ": image " + c.image + " does not exist");
    s = read_image_size(c.image, &c.width, &c.height);
    if (!s) return s.prefix(where);
    s = validate(c);
    if (!s) return s.prefix(where);
  }
  return cameras;
}

Status write_middlebury_cameras(const std::string& par_path, const std::vector<Camera>& cameras) {
  std::string out = std::to_string(cameras.size()) + "\n";
  const fs::path folder = fs::path(par_path).parent_path();
  auto num = [](double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, " %.17g", v);
    return std::string(buf);
  };
  for (const Camera& c : cameras) {
    if (!c.distortion.is_identity())
      return Status::error(par_path + ": camera '" + c.name + "' has lens distortion, which Middlebury files cannot store");
    const fs::path image(c.image);
    std::string name = (image.is_absolute() && !folder.empty() ? image.lexically_relative(fs::absolute(folder)) : image).generic_string();
    if (name.empty() || name.find(' ') != std::string::npos)
      return Status::error(par_path + ": camera '" + c.name + "' has an image path Middlebury files cannot store");
    out += name;
    for (double v : {c.fx, c.skew, c.cx - 0.5, 0.0, c.fy, c.cy - 0.5, 0.0, 0.0, 1.0}) out += num(v);
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) out += num(c.R[col][row]);
    for (int k = 0; k < 3; ++k) out += num(c.t[k]);
    out += "\n";
  }
  if (!folder.empty()) MACHTEX_RETURN_IF_ERROR(make_directories(folder.string()));
  return write_file_atomically(par_path, out);
}

const char* to_string(CameraFormat f) {
  switch (f) {
    case CameraFormat::json: return "json";
    case CameraFormat::colmap: return "colmap";
    case CameraFormat::nerf: return "nerf";
    case CameraFormat::bundler: return "bundler";
    case CameraFormat::middlebury: return "middlebury";
  }
  return "?";
}

bool parse_camera_format(const std::string& text, CameraFormat* out) {
  for (CameraFormat f : {CameraFormat::json, CameraFormat::colmap, CameraFormat::nerf, CameraFormat::bundler,
                         CameraFormat::middlebury})
    if (text == to_string(f)) {
      *out = f;
      return true;
    }
  return false;
}

namespace {
const char* const kFormats = "json, colmap, nerf, bundler, middlebury";
}

Result<CameraFormat> detect_camera_format(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return CameraFormat::colmap;
  if (!fs::exists(path, ec)) return Status::error(path + ": no such file");
  const std::string name = lower(fs::path(path).filename().string());
  if (name == "cameras.txt" || name == "images.txt" || name == "cameras.bin" || name == "images.bin")
    return CameraFormat::colmap;
  if (lower(fs::path(path).extension().string()) == ".bin") return CameraFormat::colmap;
  auto text = read_text_file(path);
  if (!text) return text.status();
  if (text->rfind("# Bundle file", 0) == 0 || name == "bundle.out") return CameraFormat::bundler;
  const size_t first = text->find_first_not_of(" \t\r\n");
  if (first != std::string::npos && (*text)[first] == '{') {
    // Tell the project's {"cameras": [...]} from NeRF's {"frames": [...]} by their top-level key.
    const size_t frames = text->find("\"frames\""), cams = text->find("\"cameras\"");
    if (frames != std::string::npos && (cams == std::string::npos || frames < cams)) return CameraFormat::nerf;
    return CameraFormat::json;
  }
  long count = 0;
  const auto lines = content_lines(*text);
  if (!lines.empty() && parse_count(lines[0].second, &count)) return CameraFormat::middlebury;
  return Status::error(path + ": unknown camera file format (known: " + std::string(kFormats) + ")");
}

Result<std::vector<Camera>> read_cameras(const std::string& path, const std::string& format) {
  CameraFormat f;
  if (format == "auto" || format.empty()) {
    auto detected = detect_camera_format(path);
    if (!detected) return detected.status();
    f = *detected;
  } else if (!parse_camera_format(format, &f)) {
    return Status::error("unknown camera format '" + format + "' (known: auto, " + std::string(kFormats) + ")");
  }
  switch (f) {
    case CameraFormat::json: {
      auto set = read_camera_json(path);
      if (!set) return set.status();
      return std::move(set->cameras);
    }
    case CameraFormat::colmap: return read_colmap(path);
    case CameraFormat::nerf: return read_nerf_transforms(path);
    case CameraFormat::bundler: return read_bundler(path);
    case CameraFormat::middlebury: return read_middlebury_cameras(path);
  }
  return Status::error(path + ": unknown camera format");
}

Status write_cameras(const std::string& path, const std::vector<Camera>& cameras, const std::string& format) {
  CameraFormat f;
  if (format == "auto" || format.empty()) {
    const std::string name = lower(fs::path(path).filename().string());
    const std::string ext = lower(fs::path(path).extension().string());
    auto ends_with = [&](const std::string& suffix) {
      return name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    if (ends_with("transforms.json")) f = CameraFormat::nerf;
    else if (ext == ".json") f = CameraFormat::json;
    else if (ext == ".out") f = CameraFormat::bundler;
    else if (ends_with("_par.txt")) f = CameraFormat::middlebury;
    else if (ext.empty() || name == "cameras.txt") f = CameraFormat::colmap;
    else
      return Status::error(path + ": cannot tell the camera format from the name; give it (" + std::string(kFormats) + ")");
  } else if (!parse_camera_format(format, &f)) {
    return Status::error("unknown camera format '" + format + "' (known: auto, " + std::string(kFormats) + ")");
  }
  switch (f) {
    case CameraFormat::json: {
      const std::string folder = parent_path(path);
      if (!folder.empty()) MACHTEX_RETURN_IF_ERROR(make_directories(folder));
      return write_camera_json(path, cameras);
    }
    case CameraFormat::colmap:
      return write_colmap_text(fs::path(path).extension().empty() ? path : fs::path(path).parent_path().string(), cameras);
    case CameraFormat::nerf: return write_nerf_transforms(path, cameras);
    case CameraFormat::bundler: return write_bundler(path, cameras);
    case CameraFormat::middlebury: return write_middlebury_cameras(path, cameras);
  }
  return Status::error(path + ": unknown camera format");
}

}  // namespace machtex
