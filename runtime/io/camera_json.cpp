#include "runtime/io/camera_json.h"

#include <cmath>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "runtime/file_util.h"

namespace machtex {

using nlohmann::json;

namespace {

struct Reader {
  std::string where;  // "cameras.json: camera 'photo_00'"
  Status error(const std::string& what) const { return Status::error(where + ": " + what); }

  Status number(const json& j, const std::string& key, double* out) const {
    if (!j.is_number()) return error("'" + key + "' must be a number");
    *out = j.get<double>();
    if (!std::isfinite(*out)) return error("'" + key + "' is not finite");
    return Status::ok();
  }
  Status integer(const json& parent, const char* key, int* out) const {
    if (!parent.contains(key)) return error(std::string("missing key '") + key + "'");
    const json& j = parent[key];
    if (!j.is_number_integer()) return error(std::string("'") + key + "' must be an integer");
    constexpr int64_t kLimit = int64_t(1) << 30;
    if (j.is_number_unsigned() ? j.get<uint64_t>() > uint64_t(kLimit)
                               : (j.get<int64_t>() > kLimit || j.get<int64_t>() < -kLimit))
      return error(std::string("'") + key + "' is out of range");
    *out = j.get<int>();
    return Status::ok();
  }
  Status matrix3(const json& parent, const char* key, double m[3][3]) const {
    if (!parent.contains(key)) return error(std::string("missing key '") + key + "'");
    const json& j = parent[key];
    if (!j.is_array() || j.size() != 3) return error(std::string("'") + key + "' must be a 3x3 array of rows");
    for (int r = 0; r < 3; ++r) {
      if (!j[r].is_array() || j[r].size() != 3)
        return error(std::string("'") + key + "' must be a 3x3 array of rows");
      for (int c = 0; c < 3; ++c)
        MACHTEX_RETURN_IF_ERROR(number(j[r][c], std::string(key) + "[" + std::to_string(r) + "][" +
                                                     std::to_string(c) + "]", &m[r][c]));
    }
    return Status::ok();
  }
};

std::string relative_image_path(const std::string& image, const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path abs_image = fs::absolute(image, ec);
  fs::path abs_folder = fs::absolute(folder, ec);
  fs::path rel = abs_image.lexically_relative(abs_folder);
  if (rel.empty() || *rel.begin() == "..") return image;
  return rel.generic_string();
}

}  // namespace

int find_camera(const std::vector<Camera>& cameras, const std::string& name) {
  for (size_t i = 0; i < cameras.size(); ++i)
    if (cameras[i].name == name) return int(i);
  return -1;
}

Result<CameraSet> parse_camera_json(const std::string& text, const std::string& name,
                                    const std::string& folder) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for numbers beyond double ("1e999"): both are bad input.
    std::string what = e.what();
    const auto pos = what.find("] ");
    return Status::error(name + ": not valid JSON (" + (pos == std::string::npos ? what : what.substr(pos + 2)) + ")");
  }
  if (!root.is_object() || !root.contains("cameras") || !root["cameras"].is_array())
    return Status::error(name + ": expected an object with a 'cameras' array");
  CameraSet set;
  set.folder = folder;
  std::set<std::string> names;
  size_t index = 0;
  for (const json& j : root["cameras"]) {
    Reader r{name + ": camera " + std::to_string(index)};
    if (!j.is_object()) return r.error("must be an object");
    Camera c;
    if (!j.contains("name") || !j["name"].is_string()) return r.error("missing string key 'name'");
    c.name = j["name"].get<std::string>();
    r.where = name + ": camera '" + c.name + "'";
    if (c.name.empty()) return r.error("'name' is empty");
    if (!names.insert(c.name).second) return r.error("duplicate camera name");
    if (j.contains("image")) {
      if (!j["image"].is_string()) return r.error("'image' must be a string");
      c.image = j["image"].get<std::string>();
      if (!c.image.empty()) c.image = join_path(folder, c.image);
    }
    MACHTEX_RETURN_IF_ERROR(r.integer(j, "width", &c.width));
    MACHTEX_RETURN_IF_ERROR(r.integer(j, "height", &c.height));
    if (c.width <= 0 || c.height <= 0) return r.error("width and height must be positive");
    double K[3][3], R[3][3];
    MACHTEX_RETURN_IF_ERROR(r.matrix3(j, "K", K));
    MACHTEX_RETURN_IF_ERROR(r.matrix3(j, "R", R));
    if (K[1][0] != 0 || K[2][0] != 0 || K[2][1] != 0 || K[2][2] != 1)
      return r.error("K must be upper triangular with K[2] = [0, 0, 1]");
    c.fx = K[0][0];
    c.skew = K[0][1];
    c.cx = K[0][2];
    c.fy = K[1][1];
    c.cy = K[1][2];
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) c.R[col][row] = R[row][col];
    if (!j.contains("t")) return r.error("missing key 't'");
    const json& t = j["t"];
    if (!t.is_array() || t.size() != 3) return r.error("'t' must be an array of 3 numbers");
    for (int i = 0; i < 3; ++i)
      MACHTEX_RETURN_IF_ERROR(r.number(t[i], "t[" + std::to_string(i) + "]", &c.t[i]));
    if (j.contains("distortion")) {
      const json& d = j["distortion"];
      if (!d.is_object()) return r.error("'distortion' must be an object");
      static const char* keys[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"};
      double* fields[] = {&c.distortion.k1, &c.distortion.k2, &c.distortion.p1, &c.distortion.p2,
                          &c.distortion.k3, &c.distortion.k4, &c.distortion.k5, &c.distortion.k6};
      for (auto it = d.begin(); it != d.end(); ++it) {
        int found = -1;
        for (int i = 0; i < 8; ++i)
          if (it.key() == keys[i]) found = i;
        if (found < 0) return r.error("unknown distortion coefficient '" + it.key() + "'");
        MACHTEX_RETURN_IF_ERROR(r.number(it.value(), "distortion." + it.key(), fields[found]));
      }
    }
    Status s = validate(c);
    if (!s) return Status::error(name + ": " + s.message());
    set.cameras.push_back(std::move(c));
    ++index;
  }
  if (set.cameras.empty()) return Status::error(name + ": the 'cameras' array is empty");
  return set;
}

Result<CameraSet> read_camera_json(const std::string& path) {
  auto text = read_text_file(path);
  if (!text) return text.status();
  return parse_camera_json(*text, path, parent_path(path));
}

Status write_camera_json(const std::string& path, const std::vector<Camera>& cameras) {
  const std::string folder = parent_path(path);
  json list = json::array();
  for (const Camera& c : cameras) {
    json j;
    j["name"] = c.name;
    j["image"] = c.image.empty() ? std::string() : relative_image_path(c.image, folder);
    j["width"] = c.width;
    j["height"] = c.height;
    j["K"] = {{c.fx, c.skew, c.cx}, {0.0, c.fy, c.cy}, {0.0, 0.0, 1.0}};
    json R = json::array();
    for (int row = 0; row < 3; ++row) R.push_back({c.R[0][row], c.R[1][row], c.R[2][row]});
    j["R"] = R;
    j["t"] = {c.t.x, c.t.y, c.t.z};
    if (!c.distortion.is_identity()) {
      const Distortion& d = c.distortion;
      j["distortion"] = {{"k1", d.k1}, {"k2", d.k2}, {"p1", d.p1}, {"p2", d.p2},
                         {"k3", d.k3}, {"k4", d.k4}, {"k5", d.k5}, {"k6", d.k6}};
    }
    list.push_back(std::move(j));
  }
  json root;
  root["cameras"] = list;
  return write_file_atomically(path, root.dump(2) + "\n");
}

}  // namespace machtex
