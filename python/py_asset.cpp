// machtex.Asset (zero-copy read-only views of a loaded .mtex, runtime/ASSET_FORMAT.md),
// machtex.Camera, camera files and images.

#include "py_common.h"
#include "runtime/asset.h"
#include "runtime/camera.h"
#include "runtime/hole_fill.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"
#include "runtime/parallel.h"
#include "runtime/sample_codec.h"
#include "runtime/voxel_index.h"

namespace machtex::py {
namespace {

using pyb::arg;

pyb::array vec3_array(const glm::dvec3& v) {
  pyb::array_t<double> a(3);
  for (int i = 0; i < 3; ++i) a.mutable_at(i) = v[i];
  return a;
}

glm::dvec3 to_dvec3(const pyb::handle& obj, const char* what) {
  auto a = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(obj);
  if (!a || a.size() != 3) raise(std::string(what) + ": expected 3 numbers");
  return {a.at(0), a.at(1), a.at(2)};
}

pyb::array rotation_array(const glm::dmat3& R) {
  pyb::array_t<double> a({3, 3});
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.mutable_at(r, c) = R[c][r];  // GLM is column-major
  return a;
}

void bind_camera(pyb::module_& m) {
  pyb::class_<Camera>(m, "Camera",
                      "A pinhole camera with optional lens distortion (runtime/camera.h), OpenCV/COLMAP convention:\n"
                      "x_c = R X + t (R world-to-camera, +z forward, +x right, +y down), pixel =\n"
                      "(fx x'/z + skew y'/z + cx, fy y'/z + cy) with the origin at the top-left corner of the\n"
                      "top-left pixel (its centre is (0.5, 0.5)). Metres and pixels.")
      .def(pyb::init<>())
      .def_readwrite("name", &Camera::name, "unique within a camera set")
      .def_readwrite("image", &Camera::image, "the photograph's (or ground truth's) path, as read")
      .def_readwrite("width", &Camera::width, "pixels")
      .def_readwrite("height", &Camera::height, "pixels")
      .def_readwrite("fx", &Camera::fx, "focal length, pixels")
      .def_readwrite("fy", &Camera::fy, "focal length, pixels")
      .def_readwrite("cx", &Camera::cx, "principal point, pixels (pixel-corner origin)")
      .def_readwrite("cy", &Camera::cy, "principal point, pixels (pixel-corner origin)")
      .def_readwrite("skew", &Camera::skew)
      .def_property(
          "R", [](const Camera& c) { return rotation_array(c.R); },
          [](Camera& c, const pyb::handle& obj) {
            auto a = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(obj);
            if (!a || a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3) raise("Camera.R: expected a 3 x 3 array");
            for (int r = 0; r < 3; ++r)
              for (int col = 0; col < 3; ++col) c.R[col][r] = a.at(r, col);
          },
          "(3, 3) float64: world-to-camera rotation, rows as in the camera file (a copy)")
      .def_property(
          "t", [](const Camera& c) { return vec3_array(c.t); },
          [](Camera& c, const pyb::handle& obj) { c.t = to_dvec3(obj, "Camera.t"); },
          "(3,) float64: world-to-camera translation, metres (a copy)")
      .def_property(
          "distortion",
          [](const Camera& c) {
            const Distortion& d = c.distortion;
            pyb::dict out;
            out["k1"] = d.k1, out["k2"] = d.k2, out["p1"] = d.p1, out["p2"] = d.p2;
            out["k3"] = d.k3, out["k4"] = d.k4, out["k5"] = d.k5, out["k6"] = d.k6;
            return out;
          },
          [](Camera& c, const pyb::dict& d) {
            Distortion x;
            for (auto item : d) {
              const std::string k = pyb::str(item.first);
              const double v = item.second.cast<double>();
              if (k == "k1") x.k1 = v; else if (k == "k2") x.k2 = v; else if (k == "p1") x.p1 = v;
              else if (k == "p2") x.p2 = v; else if (k == "k3") x.k3 = v; else if (k == "k4") x.k4 = v;
              else if (k == "k5") x.k5 = v; else if (k == "k6") x.k6 = v;
              else raise("Camera.distortion: unknown coefficient '" + k + "' (k1 k2 p1 p2 k3 k4 k5 k6)");
            }
            c.distortion = x;
          },
          "OpenCV's rational model {k1, k2, p1, p2, k3, k4, k5, k6}; all 0 = none")
      .def("center", [](const Camera& c) { return vec3_array(c.center()); }, "(3,) camera centre, world metres")
      .def("forward", [](const Camera& c) { return vec3_array(c.forward()); }, "(3,) viewing direction (+z), world")
      .def(
          "project",
          [](const Camera& c, const pyb::handle& obj) {
            auto p = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(obj);
            if (!p || p.ndim() != 2 || p.shape(1) != 3) raise("Camera.project: expected (n, 3) world points");
            const pyb::ssize_t n = p.shape(0);
            pyb::array_t<double> pixels({n, pyb::ssize_t(2)}), depth(n);
            for (pyb::ssize_t i = 0; i < n; ++i) {
              glm::dvec2 px(NAN);
              double z = NAN;
              if (!c.project({p.at(i, 0), p.at(i, 1), p.at(i, 2)}, &px, &z)) px = glm::dvec2(NAN), z = NAN;
              pixels.mutable_at(i, 0) = px.x;
              pixels.mutable_at(i, 1) = px.y;
              depth.mutable_at(i) = z;
            }
            return pyb::make_tuple(pixels, depth);
          },
          arg("points"), "World points (n, 3) -> (pixels (n, 2), depth (n,)); NaN behind the camera.")
      .def("validate", [](const Camera& c) { check(validate(c)); },
           "Raises machtex.Error unless the camera is valid (finite, positive size and focal lengths, R a rotation).")
      .def_static(
          "look_at",
          [](const std::string& name, int width, int height, double hfov, const pyb::handle& eye, const pyb::handle& target,
             const pyb::handle& up) {
            return look_at_camera(name, width, height, hfov, to_dvec3(eye, "eye"), to_dvec3(target, "target"),
                                  to_dvec3(up, "up"));
          },
          arg("name"), arg("width"), arg("height"), arg("hfov_degrees"), arg("eye"), arg("target"),
          arg("up") = std::vector<double>{0, 0, 1},
          "A camera at `eye` looking at `target` (world metres), horizontal field of view in degrees.")
      .def("__repr__", [](const Camera& c) {
        return "<machtex.Camera '" + c.name + "' " + std::to_string(c.width) + "x" + std::to_string(c.height) + ">";
      });

  m.def(
      "read_cameras", [](const std::string& path) { return take(read_camera_json(path)).cameras; }, arg("path"),
      "Reads the project's camera file (JSON, docs/cameras.md 'Camera file (JSON)'); image paths come back resolved\n"
      "against the file's folder. Every key is checked (machtex.Error names the file, camera and key).");
  m.def(
      "write_cameras", [](const std::string& path, const std::vector<Camera>& cameras) { check(write_camera_json(path, cameras)); },
      arg("path"), arg("cameras"), "Writes a camera file (JSON).");
  m.def(
      "read_image",
      [](const std::string& path, int channels) { return from_image(take(read_image_linear(path, channels))); },
      arg("path"), arg("channels") = 0,
      "Reads an image file into linear-light float32 (height, width[, channels]); sRGB files are\n"
      "decoded. channels: 0 = the file's, or 1, 3, 4 to convert.");
  m.def(
      "write_image",
      [](const std::string& path, const pyb::handle& image) { check(write_image_linear(path, to_image(image, 0, "image"))); },
      arg("path"), arg("image"),
      "Writes a linear-light float image: PNG/JPEG/TIFF sRGB-encoded 8-bit, EXR as float (temporary name, renamed).");
}

const AssetView& av(const pyb::object& self) { return self.cast<const Asset&>().view(); }

using AssetClass = pyb::class_<Asset>;

// Asset.read / parse and the header: atlas size, texel size, encoding, pages, options, cameras.
void bind_asset_reading(AssetClass& c) {
  c.def_static(
          "read", [](const std::string& path) { return take(Asset::read(path)); }, arg("path"),
          "Reads and validates a .mtex file; a truncated, corrupt or newer file raises machtex.Error naming it.")
      .def_static(
          "parse",
          [](const pyb::bytes& data, const std::string& name) {
            const std::string s = data;
            return take(Asset::parse(std::vector<uint8_t>(s.begin(), s.end()), name));
          },
          arg("data"), arg("name") = "<memory>", "Parses and validates a file image held in memory (bytes).")
      .def_property_readonly("atlas_width", [](const pyb::object& s) { return av(s).atlas_width; }, "texels")
      .def_property_readonly("atlas_height", [](const pyb::object& s) { return av(s).atlas_height; },
                             "texels (all pages, stacked vertically)")
      .def_property_readonly("atlas_shape", [](const pyb::object& s) {
        return pyb::make_tuple(av(s).atlas_height, av(s).atlas_width);
      }, "(height, width): the shape of every per-atlas-texel image")
      .def_property_readonly("texel_size", [](const pyb::object& s) { return av(s).texel_size; }, "metres per texel (informative)")
      .def_property_readonly("encoding", [](const pyb::object& s) { return std::string(to_string(av(s).encoding)); },
                             "'srgb8' (10-byte samples) or 'half' (16-byte samples)")
      .def_property_readonly("pages", [](const pyb::object& s) { return av(s).pages; }, "atlas pages stacked vertically")
      .def_property_readonly("seam_radius", [](const pyb::object& s) { return av(s).seam_radius; },
                             "texels beyond each chart that the seam map covers")
      .def_property_readonly("file_bytes", [](const pyb::object& s) { return s.cast<const Asset&>().file_bytes(); },
                             "size of the file read (0 for an asset made in memory)")
      .def_property_readonly("bake_options", [](const pyb::object& s) {
        pyb::dict d;
        for (const auto& [k, v] : av(s).bake_options) d[pyb::str(k)] = v;
        return d;
      }, "the bake options recorded in the file (informative text)")
      .def_property_readonly("cameras", [](const pyb::object& s) { return av(s).cameras; },
                             "the capture cameras (a list of machtex.Camera; samples name them by index)");
}

// The mesh and the texel tables, as numpy views of the chunks.
void bind_asset_tables(AssetClass& c) {
  c.def_property_readonly("positions", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view_of(reinterpret_cast<const float*>(a.positions.data), {pyb::ssize_t(a.positions.size), 3}, s);
      }, "(vertices, 3) float32: the proxy mesh's vertex positions, world metres (chunk MPOS)")
      .def_property_readonly("uvs", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view_of(reinterpret_cast<const float*>(a.uvs.data), {pyb::ssize_t(a.uvs.size), 2}, s);
      }, "(vertices, 2) float32: atlas uv per vertex, origin at the atlas's top-left corner (MUV0)")
      .def_property_readonly("indices", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view_of(a.indices.data, {pyb::ssize_t(a.indices.size / 3), 3}, s);
      }, "(triangles, 3) uint32: vertex indices, counter-clockwise from the front (MIDX)")
      .def_property_readonly("texels", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view(texel_dtype(), {pyb::ssize_t(a.texels.size)}, {24}, a.texels.data, s);
      }, "(texel records,) TEXEL_DTYPE (TEXL, 24 bytes): 'texel' u4 = y * atlas_width + x; 'position' (3,) f4\n"
         "world metres of the texel centre; 'normal' (2,) i2 octahedral snorm16 (normals() decodes);\n"
         "'flags' u2 (bit 0 TEXEL_UNSEEN: no camera sees it). Strictly ascending by texel.")
      .def_property_readonly("sample_offsets", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view_of(a.sample_offsets.data, {pyb::ssize_t(a.sample_offsets.size)}, s);
      }, "(texel records + 1,) uint64 CSR offsets (TOFF): record k's samples are [offsets[k], offsets[k + 1])")
      .def_property_readonly("samples", [](const pyb::object& s) {
        const AssetView& a = av(s);
        if (a.encoding == SampleEncoding::srgb8)
          return view(sample8_dtype(), {pyb::ssize_t(a.samples8.size)}, {10}, a.samples8.data, s);
        return view(sample_half_dtype(), {pyb::ssize_t(a.samples_half.size)}, {16}, a.samples_half.data, s);
      }, "(samples,) the (texel, visible camera) samples as stored (SMPL), per record in ascending camera\n"
         "order. srgb8: SAMPLE8_DTYPE, 'camera' u2, 't_n' (3,) u1 sRGB codes, 't_m' (3,) i1 signed code\n"
         "difference (code(t) = t_n + t_m), 'weight' u1 border weight /255. half: SAMPLE_HALF_DTYPE, 'camera'\n"
         "u2, 'weight' u2 unorm16, 't_n' and 't_m' (3,) f2 linear light. decode_samples() gives linear float32.");
}

// The seam map, the relief heights and the gutter, as numpy views.
void bind_asset_seams_and_relief(AssetClass& c) {
  c.def_property_readonly("texel_charts", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view_of(a.texel_charts.data, {pyb::ssize_t(a.texel_charts.size)}, s);
      }, "(texel records,) uint32 chart id per record (CHRT); empty without a seam map")
      .def_property_readonly("seam_crossings", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view(seam_crossing_dtype(), {pyb::ssize_t(a.seam_crossings.size)}, {32}, a.seam_crossings.data, s);
      }, "(crossings,) SEAM_CROSSING_DTYPE (SEAM, 32 bytes): the seam map's ghost texels: for texel position\n"
         "'x', 'y' (i4, possibly outside the atlas) just off chart 'chart', the surface continues in\n"
         "'target_chart' at texel coordinates 'target' (2,) f4; 'rotation' (2,) f4 = (cos, sin) between the\n"
         "charts' texel axes. Sorted by (chart, y, x); empty without a seam map.")
      .def_property_readonly("has_relief", [](const pyb::object& s) { return av(s).has_relief(); },
                             "whether the asset stores relief heights (chunks HGHT and HPAG)")
      .def_property_readonly("heights", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view_of(a.heights.data, {pyb::ssize_t(a.heights.size)}, s);
      }, "(texel records,) float32: the height h of each record along its normal, metres (HGHT): its samples\n"
         "were taken where the cameras see position + h * normal; empty without relief")
      .def_property_readonly("relief_pages", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view(pyb::dtype::of<float>(), {pyb::ssize_t(a.relief_pages.size), 3}, {16, 4}, a.relief_pages.data, s);
      }, "(pages, 3) float32: per atlas page h_min, h_max of its heights and the bake's range (HPAG); empty\n"
         "without relief")
      .def_property_readonly("gutter", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view(gutter_dtype(), {pyb::ssize_t(a.gutter.size)}, {8}, a.gutter.data, s);
      }, "(gutter texels,) GUTTER_DTYPE (GUTR): 'texel' u4 atlas index of a texel around a chart, 'source' u4\n"
         "the texel record whose colour it repeats after each blend");
}

// A volume asset's grid and voxel index (runtime/ASSET_FORMAT.md "Volume assets").
void bind_asset_volume(AssetClass& c) {
  c.def_property_readonly("is_volume", [](const pyb::object& s) { return av(s).is_volume(); },
                          "whether the asset's texel records are the voxels of a sparse grid (bake --texture-space volume)")
      .def_property_readonly("voxel_grid", [](const pyb::object& s) -> pyb::object {
        const AssetView& a = av(s);
        if (!a.is_volume()) return pyb::none();
        pyb::dict d;
        d["origin"] = pyb::make_tuple(a.voxel_grid.origin[0], a.voxel_grid.origin[1], a.voxel_grid.origin[2]);
        d["voxel_size"] = a.voxel_grid.voxel_size;
        return d;
      }, "{'origin': the corner of voxel (0, 0, 0), world metres, 'voxel_size': metres} (VOXG); None for an atlas\n"
         "asset. Voxel (i, j, k) covers origin + voxel_size * [i, i + 1) x [j, j + 1) x [k, k + 1).")
      .def_property_readonly("voxel_bricks", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return view(voxel_brick_dtype(), {pyb::ssize_t(a.voxel_bricks.size)}, {80}, a.voxel_bricks.data, s);
      }, "(bricks,) VOXEL_BRICK_DTYPE (VOXB, 80 bytes): the index, bricks of 8^3 voxels strictly ascending by\n"
         "(z, y, x): 'x', 'y', 'z' i4 brick coordinates (voxels 8 x .. 8 x + 7), 'first' u4 the record of its\n"
         "first voxel, 'occupancy' (8,) u8: voxel (a, b, c) of the brick is bit a + 8 b of word c. Empty for an\n"
         "atlas asset.")
      .def("voxel_coords", [](const pyb::object& s) {
        const AssetView& a = av(s);
        if (!a.is_volume()) raise("voxel_coords: not a volume asset (it has no voxel grid)");
        const VoxelIndex index(a.voxel_bricks);
        std::vector<int32_t> out(3 * index.voxel_count());
        parallel_for(index.voxel_count(), 1 << 14, [&](size_t b, size_t e) {
          for (size_t r = b; r < e; ++r) {
            const glm::ivec3 v = index.voxel(r);
            out[3 * r] = v.x, out[3 * r + 1] = v.y, out[3 * r + 2] = v.z;
          }
        });
        return adopt(std::move(out), {pyb::ssize_t(index.voxel_count()), 3});
      }, "(texel records, 3) int32: each record's voxel (i, j, k), decoded from the index (a new array)")
      .def("voxel_records", [](const pyb::object& s, const pyb::handle& coords) {
        const AssetView& a = av(s);
        if (!a.is_volume()) raise("voxel_records: not a volume asset (it has no voxel grid)");
        auto c = pyb::array_t<int32_t, pyb::array::c_style | pyb::array::forcecast>::ensure(coords);
        if (!c || c.ndim() != 2 || c.shape(1) != 3) raise("voxel_records: expected an (n, 3) array of voxel coordinates");
        const VoxelIndex index(a.voxel_bricks);
        const size_t n = size_t(c.shape(0));
        std::vector<int64_t> out(n);
        const int32_t* p = c.data();
        for (size_t i = 0; i < n; ++i) out[i] = index.find({p[3 * i], p[3 * i + 1], p[3 * i + 2]});
        return adopt(std::move(out), {pyb::ssize_t(n)});
      }, pyb::arg("coords"), "(n,) int64: the texel record of each voxel (i, j, k) of `coords` (n, 3), -1 where the grid\n"
         "has none");
}

// Arrays derived from the tables (new arrays, not views) and repr.
void bind_asset_derived(AssetClass& c) {
  c.def(
          "decode_samples",
          [](const pyb::object& s, pyb::ssize_t start, pyb::object stop_obj) {
            const AssetView& a = av(s);
            const pyb::ssize_t count = pyb::ssize_t(a.sample_count());
            pyb::ssize_t stop = stop_obj.is_none() ? count : stop_obj.cast<pyb::ssize_t>();
            if (start < 0 || stop < start || stop > count)
              raise("decode_samples: [" + std::to_string(start) + ", " + std::to_string(stop) + ") is not within the " +
                    std::to_string(count) + " samples");
            const size_t n = size_t(stop - start);
            std::vector<float> t_n(3 * n), t_m(3 * n), weight(n);
            parallel_for(n, 1 << 14, [&](size_t b, size_t e) {
              for (size_t i = b; i < e; ++i) {
                const size_t k = size_t(start) + i;
                glm::vec3 tn, tm;
                if (a.encoding == SampleEncoding::srgb8) {
                  decode_srgb8(a.samples8[k], &tn, &tm);
                  weight[i] = a.samples8[k].weight / 255.f;
                } else {
                  decode_half(a.samples_half[k], &tn, &tm);
                  weight[i] = a.samples_half[k].weight / 65535.f;
                }
                for (int c = 0; c < 3; ++c) t_n[3 * i + c] = tn[c], t_m[3 * i + c] = tm[c];
              }
            });
            return pyb::make_tuple(adopt(std::move(t_n), {pyb::ssize_t(n), 3}), adopt(std::move(t_m), {pyb::ssize_t(n), 3}),
                                   adopt(std::move(weight), {pyb::ssize_t(n)}));
          },
          arg("start") = 0, arg("stop") = pyb::none(),
          "Samples [start, stop) decoded as the runtime decodes them: (t_n (n, 3), t_m (n, 3), border weight (n,)),\n"
          "float32, t_n and t_m in linear light (t = t_n + t_m), weights in [0, 1]. A new array (16 bytes a sample\n"
          "of t_n and t_m each); decode a range to keep memory small.")
      .def("sample_records", [](const pyb::object& s) {
        const AssetView& a = av(s);
        std::vector<uint32_t> rec(a.sample_count());
        parallel_for(a.texels.size, 1 << 14, [&](size_t b, size_t e) {
          for (size_t r = b; r < e; ++r)
            for (uint64_t k = a.sample_offsets[r]; k < a.sample_offsets[r + 1]; ++k) rec[k] = uint32_t(r);
        });
        return adopt(std::move(rec), {pyb::ssize_t(a.sample_count())});
      }, "(samples,) uint32: the texel record of every sample (the CSR offsets expanded)")
      .def("texel_xy", [](const pyb::object& s) {
        const AssetView& a = av(s);
        std::vector<int32_t> xy(2 * a.texels.size);
        for (size_t r = 0; r < a.texels.size; ++r) {
          xy[2 * r] = int32_t(a.texels[r].texel % a.atlas_width);
          xy[2 * r + 1] = int32_t(a.texels[r].texel / a.atlas_width);
        }
        return adopt(std::move(xy), {pyb::ssize_t(a.texels.size), 2});
      }, "(texel records, 2) int32: each record's atlas texel (x, y)")
      .def("record_image", [](const pyb::object& s) {
        const AssetView& a = av(s);
        std::vector<int32_t> img(size_t(a.atlas_width) * a.atlas_height, -1);
        for (size_t r = 0; r < a.texels.size; ++r) img[a.texels[r].texel] = int32_t(r);
        return adopt(std::move(img), {pyb::ssize_t(a.atlas_height), pyb::ssize_t(a.atlas_width)});
      }, "(atlas_height, atlas_width) int32: the texel record at each atlas texel, -1 off the proxy")
      .def("normals", [](const pyb::object& s) {
        const AssetView& a = av(s);
        std::vector<float> n(3 * a.texels.size);
        for (size_t r = 0; r < a.texels.size; ++r) {
          const glm::vec3 v = decode_normal_oct(a.texels[r].normal);
          n[3 * r] = v.x, n[3 * r + 1] = v.y, n[3 * r + 2] = v.z;
        }
        return adopt(std::move(n), {pyb::ssize_t(a.texels.size), 3});
      }, "(texel records, 3) float32: unit surface normals, decoded")
      .def_property_readonly("unseen_texel_count", [](const pyb::object& s) { return unseen_texel_count(av(s)); },
                             "texel records no camera sees (the asset's holes)")
      .def("__repr__", [](const pyb::object& s) {
        const AssetView& a = av(s);
        return "<machtex.Asset " + std::to_string(a.atlas_width) + "x" + std::to_string(a.atlas_height) + ", " +
               std::to_string(a.texels.size) + " texels, " + std::to_string(a.cameras.size()) + " cameras, " +
               std::to_string(a.sample_count()) + " samples (" + to_string(a.encoding) + ")>";
      });
}

void bind_asset_class(pyb::module_& m) {
  m.attr("TEXEL_DTYPE") = texel_dtype();
  m.attr("SAMPLE8_DTYPE") = sample8_dtype();
  m.attr("SAMPLE_HALF_DTYPE") = sample_half_dtype();
  m.attr("SEAM_CROSSING_DTYPE") = seam_crossing_dtype();
  m.attr("GUTTER_DTYPE") = gutter_dtype();
  m.attr("VOXEL_BRICK_DTYPE") = voxel_brick_dtype();
  m.attr("TEXEL_UNSEEN") = int(kTexelUnseen);

  AssetClass c(m, "Asset",
               "A loaded, validated .mtex asset (runtime/ASSET_FORMAT.md). Its arrays are read-only numpy\n"
               "views of the file's chunks, without copies; they keep the asset alive. Records are structured\n"
               "dtypes with the format's field names (asset.texels['position'] is an (n, 3) view).");
  bind_asset_reading(c);
  bind_asset_tables(c);
  bind_asset_seams_and_relief(c);
  bind_asset_volume(c);
  bind_asset_derived(c);
}

}  // namespace

void bind_asset(pyb::module_& m) {
  bind_camera(m);
  bind_asset_class(m);
}

}  // namespace machtex::py
