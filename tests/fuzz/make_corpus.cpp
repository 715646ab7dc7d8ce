// Writes the generated part of the seed corpora (tests/fuzz/README.md): for every target a few
// small valid files, written by the project's own writers where it has one, and broken variants
// of them (truncated, a count or a keyword changed). Crash reproducers (crash-*, timeout-*,
// oom-*, leak-*) are added to the corpora by hand and never touched here.
//
//   fuzz_make_corpus tests/fuzz/corpus
//
// Camera files name the photo a.png (4x3), which the camera targets keep in their scratch folder.

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "bake/cameras/formats.h"
#include "bake/part_file.h"
#include "bake/cameras/import.h"
#include "geometry/mesh.h"
#include "geometry/mesh_io.h"
#include "runtime/asset.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/png_data.h"
#include "tests/runtime/runtime_fixtures.h"
#include "tests/fuzz/fuzz_util.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

fs::path g_corpus;   // the corpus root
fs::path g_scratch;  // where the writers write before the bytes are copied into a seed

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void seed(const std::string& target, const std::string& name, const std::string& bytes) {
  const fs::path dir = g_corpus / target;
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
}

std::string joined(const std::string& a, const std::string& b) {
  return a + std::string(fuzz::kFileSeparator) + b;
}

void must(const Status& s) {
  if (!s) {
    std::fprintf(stderr, "fuzz_make_corpus: %s\n", s.message().c_str());
    std::exit(1);
  }
}

// Two cameras of the 4x3 photos a.png and b.png; with distortion on the second when asked.
std::vector<Camera> photo_cameras(bool distortion = true) {
  std::vector<Camera> cams = test::arc_cameras(2, 4.0, 30.0, 4, 3);
  cams[0].image = "a.png";
  cams[1].image = "b.png";
  if (distortion) {
    cams[1].distortion.k1 = -0.05;
    cams[1].distortion.k2 = 0.01;
  }
  return cams;
}

// --- the asset ---------------------------------------------------------------------------------

AssetData small_asset(SampleEncoding encoding, bool seams) {
  test::PlaneAssetSpec spec;
  spec.width = 4;
  spec.height = 4;
  spec.encoding = encoding;
  spec.cameras = test::arc_cameras(2, 4.0, 30.0, 8, 6);
  spec.on_proxy = [](int, int j) { return j < 3; };  // the last row is gutter
  spec.sees = [](int i, int j, int c) { return (i + j + c) % 3 != 0; };
  spec.sample = test::random_samples(3);
  AssetData d = test::make_plane_asset(spec);
  if (seams) {
    d.pages = 1;
    d.seam_radius = 1.f;
    for (const TexelRecord& t : d.texels) d.texel_charts.push_back(t.texel % 4 < 2 ? 0u : 1u);
    // Chart 0 (columns 0, 1) continues into chart 1 (columns 2, 3) and back.
    for (int y = 0; y < 3; ++y) d.seam_crossings.push_back({2, y, 0, 1, {2.5f, y + 0.5f}, {1.f, 0.f}});
    for (int y = 0; y < 3; ++y) d.seam_crossings.push_back({1, y, 1, 0, {1.5f, y + 0.5f}, {1.f, 0.f}});
    for (uint32_t x = 0; x < 4; ++x) d.gutter.push_back({12 + x, 8 + x});
  }
  return d;
}

void asset_seeds() {
  struct Kind {
    const char* name;
    SampleEncoding encoding;
    bool seams;
  };
  for (const Kind& k : {Kind{"srgb8.mtex", SampleEncoding::srgb8, false},
                        Kind{"srgb8-seams.mtex", SampleEncoding::srgb8, true},
                        Kind{"half-seams.mtex", SampleEncoding::half, true}}) {
    auto bytes = serialize_asset(small_asset(k.encoding, k.seams));
    if (!bytes) must(bytes.status());
    const std::string s(bytes->begin(), bytes->end());
    seed("asset", k.name, s);
    if (k.seams) seed("asset", std::string("truncated-") + k.name, s.substr(0, s.size() / 2));
  }
  seed("asset", "magic-only.mtex", "\x89MTX\r\n\x1a\n");
  auto volume = serialize_asset(test::volume_asset(test::sphere_shell(3.f, glm::vec3(0.f))));  // 3 voxels across
  if (!volume) must(volume.status());
  seed("asset", "volume.mtex", std::string(volume->begin(), volume->end()));
}

// --- PNG data images and part files ---------------------------------------------------------------

void png_seeds() {
  struct Kind {
    const char* name;
    int width, height, channels, bit_depth;
  };
  for (const Kind& k : {Kind{"grey8.png", 5, 3, 1, 8}, Kind{"rgb8.png", 4, 4, 3, 8}, Kind{"rgba16.png", 3, 2, 4, 16}}) {
    PngData img;
    img.width = k.width;
    img.height = k.height;
    img.channels = k.channels;
    img.bit_depth = k.bit_depth;
    img.bytes.resize(img.row_bytes() * size_t(img.height));
    for (size_t i = 0; i < img.bytes.size(); ++i) img.bytes[i] = uint8_t(i * 37 + (i / 7) * 11);  // every filter pays
    auto bytes = encode_png(img, 6);
    if (!bytes) must(bytes.status());
    const std::string s(bytes->begin(), bytes->end());
    seed("png", k.name, s);
    if (k.channels == 3) seed("png", std::string("truncated-") + k.name, s.substr(0, s.size() - 20));
  }
  seed("png", "signature-only.png", "\x89PNG\r\n\x1a\n");
}

void part_seeds() {
  const fs::path path = g_scratch / "seed.part";
  auto writer = PartWriter::create(path.string());
  if (!writer) must(writer.status());
  const std::vector<uint32_t> counts = {3, 1, 4, 1, 5};
  must(writer->add_chunk("counts", counts));
  must(writer->begin_chunk("samples"));
  const std::string samples = "abcdefgh";
  must(writer->append(samples.data(), 4));
  must(writer->append(samples.data() + 4, 4));
  must(writer->end_chunk());
  must(writer->finish(R"({"kind": "samples", "shard": 1, "of": 2})"));
  const std::string good = slurp(path);
  seed("part", "two-chunks.part", good);
  seed("part", "truncated.part", good.substr(0, good.size() - 40));
  auto empty = PartWriter::create((g_scratch / "empty.part").string());
  if (!empty) must(empty.status());
  must(empty->finish("{}"));
  seed("part", "no-chunks.part", slurp(g_scratch / "empty.part"));
}

// --- camera files -------------------------------------------------------------------------------

void camera_json_seeds() {
  must(write_camera_json((g_scratch / "cameras.json").string(), photo_cameras()));
  const std::string good = slurp(g_scratch / "cameras.json");
  seed("camera_json", "two-cameras.json", good);
  seed("camera_json", "truncated.json", good.substr(0, good.size() / 2));
  seed("camera_json", "bad-key.json",
       R"({"cameras": [{"name": "a", "width": 4, "height": 3, "K": [[2, 0, 2], [0, 2, 1.5], [0, 0, 1]],
 "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, 1], "distortion": {"k9": 1}}]})");
}

void colmap_seeds() {
  const fs::path model = g_scratch / "colmap";
  must(write_colmap_text(model.string(), photo_cameras()));
  const std::string cameras = slurp(model / "cameras.txt"), images = slurp(model / "images.txt");
  seed("colmap_text", "two-cameras.txt", joined(cameras, images));
  seed("colmap_text", "every-model.txt",
       joined("1 SIMPLE_PINHOLE 4 3 2 2 1.5\n2 PINHOLE 4 3 2 2.1 2 1.5\n3 SIMPLE_RADIAL 4 3 2 2 1.5 0.1\n"
              "4 RADIAL 4 3 2 2 1.5 0.1 0.01\n5 OPENCV 4 3 2 2 2 1.5 0.1 0.01 0.001 0.002\n"
              "6 FULL_OPENCV 4 3 2 2 2 1.5 0.1 0.01 0.001 0.002 0.003 0.01 0.02 0.03\n",
              "1 1 0 0 0 0 0 5 1 a.png\n0.5 0.5 -1 1.5 1 7\n"
              "2 0.70710678118654752 0 0 0.70710678118654752 0 0 5 2 a.png\n\n"
              "3 1 0 0 0 0 0 5 3 a.png\n\n4 1 0 0 0 0 0 5 4 a.png\n\n"
              "5 1 0 0 0 0 0 5 5 a.png\n\n6 1 0 0 0 0 0 5 6 a.png\n\n"));
  seed("colmap_text", "fisheye.txt", joined("1 OPENCV_FISHEYE 4 3 2 2 2 1.5 0 0 0 0\n", "1 1 0 0 0 0 0 5 1 a.png\n\n"));
  seed("colmap_text", "no-camera.txt", joined("1 PINHOLE 4 3 2 2 2 1.5\n", "1 1 0 0 0 0 0 5 7 a.png\n\n"));

  // The binary model of the same two cameras (COLMAP's cameras.bin / images.bin layout).
  auto put = [](std::string* s, auto v) { s->append(reinterpret_cast<const char*>(&v), sizeof v); };
  std::string cb, ib;
  put(&cb, uint64_t(2));
  put(&cb, int32_t(1)), put(&cb, int32_t(1)), put(&cb, uint64_t(4)), put(&cb, uint64_t(3));  // PINHOLE
  for (double p : {2.0, 2.1, 2.0, 1.5}) put(&cb, p);
  put(&cb, int32_t(2)), put(&cb, int32_t(4)), put(&cb, uint64_t(4)), put(&cb, uint64_t(3));  // OPENCV
  for (double p : {2.0, 2.0, 2.0, 1.5, 0.1, 0.01, 0.001, 0.002}) put(&cb, p);
  put(&ib, uint64_t(2));
  for (uint32_t i = 1; i <= 2; ++i) {
    put(&ib, i);
    for (double q : {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 5.0}) put(&ib, q);
    put(&ib, i);
    ib += "a.png";
    ib.push_back('\0');
    put(&ib, uint64_t(i - 1));  // points: x, y, point3D id
    for (uint32_t k = 0; k + 1 < i; ++k) put(&ib, 0.5), put(&ib, 1.5), put(&ib, int64_t(-1));
  }
  seed("colmap_binary", "two-cameras.bin", joined(cb, ib));
  seed("colmap_binary", "truncated-images.bin", joined(cb, ib.substr(0, ib.size() - 20)));
  seed("colmap_binary", "truncated-cameras.bin", joined(cb.substr(0, 40), ib));
}

void nerf_seeds() {
  must(write_nerf_transforms((g_scratch / "transforms.json").string(), photo_cameras()));
  const std::string good = slurp(g_scratch / "transforms.json");
  seed("nerf", "two-frames.json", good);
  seed("nerf", "truncated.json", good.substr(0, good.size() / 2));
  seed("nerf", "angle-and-override.json",
       R"({"camera_angle_x": 1.2, "w": 4, "h": 3, "k1": 0.01, "frames": [
 {"file_path": "a", "transform_matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 3], [0, 0, 0, 1]]},
 {"file_path": "./a.png", "fl_x": 3, "cx": 2.1, "camera_angle_y": 0.9,
  "transform_matrix": [[0, 0, 1, 3], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]]}]})");
  seed("nerf", "no-intrinsics.json",
       R"({"frames": [{"file_path": "a.png", "transform_matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 3]]}]})");
}

void bundler_seeds() {
  must(write_bundler((g_scratch / "bundle" / "bundle.out").string(), photo_cameras()));
  const std::string bundle = slurp(g_scratch / "bundle" / "bundle.out");
  const std::string list = slurp(g_scratch / "bundle" / "list.txt");
  seed("bundler", "two-cameras.out", joined(bundle, list));
  seed("bundler", "unregistered.out",
       joined("# Bundle file v0.3\n2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 0\n"
              "2.5 0.01 0\n1 0 0\n0 1 0\n0 0 1\n0 0 -4\n",
              "a.png\nb.png 0 2.5\n"));
  seed("bundler", "count-mismatch.out", joined(bundle, "a.png\n"));
}

void middlebury_seeds() {
  must(write_middlebury_cameras((g_scratch / "mb" / "fuzz_par.txt").string(), photo_cameras(false)));
  seed("middlebury", "two-cameras_par.txt", slurp(g_scratch / "mb" / "fuzz_par.txt"));
  seed("middlebury", "one-camera_par.txt",
       "1\na.png 2 0 1.5 0 2 1 0 0 1 1 0 0 0 1 0 0 0 1 0 0 4\n");
  seed("middlebury", "not-a-rotation_par.txt",
       "1\na.png 2 0 1.5 0 2 1 0 0 1 2 0 0 0 1 0 0 0 1 0 0 4\n");
  seed("middlebury", "count-mismatch_par.txt", "3\na.png 2 0 1.5 0 2 1 0 0 1 1 0 0 0 1 0 0 0 1 0 0 4\n");
}

// --- meshes and cages -----------------------------------------------------------------------------

// A unit quad and a triangle sharing an edge, with normals and uvs.
Mesh small_mesh(bool attributes) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 1}};
  m.indices = {0, 1, 2, 0, 2, 3, 1, 2, 4};
  if (attributes) {
    m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 1, 0}};
    m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5f, 0.5f}};
  }
  return m;
}

void mesh_seeds() {
  for (const char* format : {"ply", "off", "stl", "om"}) {
    for (bool attributes : {false, true}) {
      if (attributes && std::string(format) == "stl") continue;
      const fs::path path = g_scratch / (std::string("mesh.") + format);
      must(write_mesh(path.string(), small_mesh(attributes)));
      const std::string bytes = slurp(path);
      const std::string name = std::string(attributes ? "attributes." : "plain.") + format;
      seed(format, name, bytes);
      if (!attributes) seed(format, "truncated-" + name, bytes.substr(0, bytes.size() * 2 / 3));
    }
  }
  seed("ply", "ascii.ply",
       "ply\nformat ascii 1.0\ncomment hand-written\nelement vertex 4\nproperty float x\nproperty float y\n"
       "property float z\nproperty float u\nproperty float v\nelement face 2\n"
       "property list uchar int vertex_indices\nend_header\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n"
       "4 0 1 2 3\n3 0 2 1\n");
  seed("ply", "big-endian.ply",
       std::string("ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                   "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n") +
           std::string("\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00"
                       "\x3f\x80\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00"
                       "\x00\x00\x00\x00\x3f\x80\x00\x00\x00\x00\x00\x00"
                       "\x03\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x02",
                       49));
  seed("off", "ascii-polygon.off", "OFF\n5 2 0\n# a comment\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 2\n4 0 1 2 3\n3 0 1 4\n");
  seed("off", "colours.off", "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n");
  seed("stl", "ascii.stl",
       "solid tri\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
       "endfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\n"
       "endfacet\nendsolid tri\n");
  seed("obj", "attributes.obj",
       "# quad and triangle\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
       "vn 0 0 1\ng quad\nf 1/1/1 2/2/1 3/3/1 4/4/1\ns off\nf -4/-3/1 -3/-2/1 -1/-1/1\n");
  seed("obj", "plain.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\nf 1 1 2\n");
  seed("obj", "normals-only.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n");
  seed("obj", "bad-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
  seed("cage", "cube-tags.obj",
       "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
       "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n"
       "t crease 2/1/0 0 1 10\nt crease 3/1/0 4 5 6 2.5\nt corner 1/1/0 7 4\nt corner 1/0/1 3 2\n"
       "t interpolateboundary 1/0/0 1\n");
  seed("cage", "uv-quad.obj",
       "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0.5\nv 2 1 0\nvt 0 0\nvt 0.5 0\nvt 1 0\nvt 0 1\nvt 0.5 1\nvt 1 1\n"
       "f 1/1 2/2 5/5 4/4\nf 2/2 3/3 6/6 5/5\n");
  seed("cage", "pentagon-and-triangle.obj",
       "v 0 0 0\nv 1 0 0\nv 1.3 1 0\nv 0.5 1.6 0\nv -0.3 1 0\nv 0.5 -1 0\nf 1 2 3 4 5\nf 2 1 6\n");
  seed("cage", "bad-crease.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nt crease 2/1/0 0 9 1\n");
}

// OM format 2.2 as OpenMesh's own writer writes it: halfedge topology, face corner uvs, status
// chunks; the format machtex's writer never produces.
void om_v2_seeds() {
  using PolyMesh = OpenMesh::PolyMesh_ArrayKernelT<>;
  PolyMesh m;
  m.request_halfedge_texcoords2D();
  m.request_vertex_normals();
  m.request_vertex_status();
  m.request_face_status();
  const auto a = m.add_vertex({0, 0, 0}), b = m.add_vertex({1, 0, 0}), c = m.add_vertex({0, 1, 0}),
             d = m.add_vertex({1, 1, 0}), e = m.add_vertex({2, 0.5f, 0});
  m.add_face(a, b, c);
  m.add_face(b, e, d, c);
  for (auto h : m.halfedges()) m.set_texcoord2D(h, {0.25f * float(h.idx() % 4), 0.5f});
  for (auto v : m.vertices()) m.set_normal(v, {0, 0, 1});
  using Options = OpenMesh::IO::Options;
  for (auto [name, options] : {std::pair<const char*, Options>{"openmesh-v2.om", Options::Binary},
                               {"openmesh-v2-uvs.om", Options(Options::Binary | Options::FaceTexCoord |
                                                              Options::VertexNormal | Options::Status)}}) {
    const fs::path path = g_scratch / name;
    if (!OpenMesh::IO::write_mesh(m, path.string(), options)) must(Status::error(std::string("cannot write ") + name));
    seed("om", name, slurp(path));
  }
}

}  // namespace
}  // namespace machtex

int main(int argc, char** argv) {
  using namespace machtex;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_FOLDER (tests/fuzz/corpus)\n", argv[0]);
    return 2;
  }
  g_corpus = argv[1];
  g_scratch = fuzz::ScratchFolder::path();
  asset_seeds();
  png_seeds();
  part_seeds();
  camera_json_seeds();
  colmap_seeds();
  nerf_seeds();
  bundler_seeds();
  middlebury_seeds();
  mesh_seeds();
  om_v2_seeds();
  return 0;
}
