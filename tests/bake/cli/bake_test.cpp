// The bake and render commands end to end on a tiny on-disk capture, and every bad input the
// issue lists: one line on stderr naming the file and the problem, a non-zero exit, no output.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstring>
#include <fstream>

#include "bake/bake_fixture.h"
#include "bake/cameras/import.h"
#include "common/test_util.h"
#include "geometry/mesh_io.h"
#include "geometry/obj_io.h"
#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/file_util.h"
#include "runtime/hole_fill.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"
#include "runtime/voxel_index.h"

namespace machtex {
namespace {

using test::expect_clean_failure;
using test::line_count;

namespace fs = std::filesystem;

struct Fixture {
  std::string dir, cameras, proxy;
  std::vector<Camera> cams;
};

Fixture make_capture() {
  Fixture f;
  f.dir = test::scratch_dir();
  f.cams = test::plane_cameras(3, 96, 72);
  fs::create_directories(f.dir + "/photos");
  for (Camera& c : f.cams) {
    c.image = f.dir + "/photos/" + c.name + ".png";
    EXPECT_TRUE(write_image_linear(c.image, test::photograph_plane(c, -1.f, 4.f, 3.f)));
  }
  f.cameras = f.dir + "/cameras.json";
  EXPECT_TRUE(write_camera_json(f.cameras, f.cams));
  f.proxy = f.dir + "/proxy.obj";
  EXPECT_TRUE(write_obj(f.proxy, test::textured_plane(-1.f, 4.f, 3.f)));
  return f;
}


std::string bake_cmd(const Fixture& f, const std::string& proxy, const std::string& cameras, const std::string& out) {
  return std::string(MACHTEX_TOOL) + " bake --proxy " + proxy + " --cameras " + cameras + " --out " + out;
}


TEST(BakeCommand, BakesAValidAssetAndRendersIt) {
  Fixture f = make_capture();
  const std::string out = f.dir + "/plane.mtex";
  auto r = test::run_command(bake_cmd(f, f.proxy, f.cameras, out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("baked"), std::string::npos);
  auto asset = Asset::read(out);
  ASSERT_TRUE(asset) << asset.message();
  EXPECT_EQ(asset->view().cameras.size(), 3u);
  EXPECT_GT(asset->view().sample_count(), asset->view().texels.size);
  // Render the middle camera back.
  auto rr = test::run_command(std::string(MACHTEX_TOOL) + " render " + out + " --cameras " + f.cameras +
                              " --camera cam_1 --mode fdi --out " + f.dir + "/render");
  ASSERT_EQ(rr.exit_code, 0) << rr.err;
  auto img = read_image_linear(f.dir + "/render/cam_1.png", 3);
  ASSERT_TRUE(img) << img.message();
  EXPECT_EQ(img->width, 96);
  EXPECT_EQ(img->height, 72);
}

// --texture-space volume (issue 25's first steps): the same capture baked into the voxels of the
// proxy's surface gives a valid volume asset whose records are those voxels, seen by the photos
// as the atlas's texels are; its bad combinations are refused with one line.
TEST(BakeCommand, VolumeTextureSpaceBakesTheSurfacesVoxels) {
  Fixture f = make_capture();
  const std::string atlas = f.dir + "/atlas.mtex", volume = f.dir + "/volume.mtex";
  auto r = test::run_command(bake_cmd(f, f.proxy, f.cameras, atlas));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_command(bake_cmd(f, f.proxy, f.cameras, volume) + " --texture-space volume");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto a = Asset::read(atlas), v = Asset::read(volume);
  ASSERT_TRUE(a) << a.message();
  ASSERT_TRUE(v) << v.message();
  ASSERT_TRUE(v->view().is_volume());
  ASSERT_FALSE(a->view().is_volume());
  const AssetView& va = a->view();
  const AssetView& vv = v->view();
  const VoxelIndex index(vv.voxel_bricks);
  ASSERT_EQ(index.voxel_count(), vv.texels.size);
  // The plane is axis-aligned: about one voxel per atlas texel (the texel size is the voxel size).
  const double ratio = double(vv.texels.size) / double(va.texels.size);
  std::printf("atlas %zu texels, volume %zu voxels (%.3fx); samples %zu against %zu\n", va.texels.size,
              vv.texels.size, ratio, vv.sample_count(), va.sample_count());
  EXPECT_GT(ratio, 0.9);
  EXPECT_LT(ratio, 1.3);
  // Each record at its voxel: its surface point inside the voxel's cube.
  const float h = vv.voxel_grid.voxel_size;
  for (size_t k = 0; k < vv.texels.size; k += 7) {
    const glm::ivec3 c = index.voxel(k);
    for (int axis = 0; axis < 3; ++axis) {
      const float lo = vv.voxel_grid.origin[axis] + h * float(c[axis]);
      EXPECT_GE(vv.texels[k].position[axis], lo - 1e-5f);
      EXPECT_LE(vv.texels[k].position[axis], lo + h + 1e-5f);
    }
  }
  // The photos see the voxels as they see the texels: the share of records seen agrees, and so
  // does the mean blended colour of the seen records away from the plane's border (where the
  // voxels beyond the last texel centre repeat the border's colour).
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (const TexelRecord& t : va.texels)
    for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], t.position[c]), hi[c] = std::max(hi[c], t.position[c]);
  auto inner = [&](const TexelRecord& t) {
    for (int c = 0; c < 3; ++c)
      if (hi[c] - lo[c] > 1e-3f && (t.position[c] < lo[c] + 0.1f * (hi[c] - lo[c]) || t.position[c] > hi[c] - 0.1f * (hi[c] - lo[c])))
        return false;
    return true;
  };
  auto mean_seen = [&](const AssetView& asset, double* seen_share) {
    ViewTexture t;
    BlendOptions o;
    blend_view(asset, glm::vec3(asset.cameras[1].center()), o, &t);
    glm::dvec3 sum(0);
    size_t n = 0, seen = 0;
    for (size_t k = 0; k < asset.texels.size; ++k) {
      const uint32_t texel = asset.texels[k].texel;
      if (t.state[texel] != ViewTexture::kSeen) continue;
      ++seen;
      if (!inner(asset.texels[k])) continue;
      sum += glm::dvec3(t.rgb[3 * texel], t.rgb[3 * texel + 1], t.rgb[3 * texel + 2]);
      ++n;
    }
    *seen_share = double(seen) / double(asset.texels.size);
    return sum / double(std::max<size_t>(n, 1));
  };
  double seen_atlas, seen_volume;
  const glm::dvec3 ma = mean_seen(va, &seen_atlas), mv = mean_seen(vv, &seen_volume);
  EXPECT_NEAR(seen_volume, seen_atlas, 0.03);
  std::printf("seen %.3f against %.3f; mean colour inside (%.4f %.4f %.4f) against (%.4f %.4f %.4f)\n", seen_volume,
              seen_atlas, mv.x, mv.y, mv.z, ma.x, ma.y, ma.z);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mv[c], ma[c], 0.01) << c;
  // Rendered from a photo's camera through the volume lookup, the volume asset gives the atlas
  // asset's frame: the same pixels drawn, and close colours where both are seen.
  for (const char* which : {"atlas", "volume"}) {
    auto rr = test::run_command(std::string(MACHTEX_TOOL) + " render " + f.dir + "/" + which + ".mtex --cameras " +
                                f.cameras + " --camera cam_1 --mode fdi --out " + f.dir + "/render_" + which);
    ASSERT_EQ(rr.exit_code, 0) << rr.err;
  }
  auto ia = read_image_linear(f.dir + "/render_atlas/cam_1.png", 3), iv = read_image_linear(f.dir + "/render_volume/cam_1.png", 3);
  ASSERT_TRUE(ia && iv);
  double se = 0;
  size_t n = 0;
  for (size_t i = 0; i < ia->pixels.size(); ++i) {
    const double d = double(ia->pixels[i]) - double(iv->pixels[i]);
    se += d * d;
    ++n;
  }
  const double psnr = 10.0 * std::log10(1.0 / std::max(se / double(n), 1e-12));
  std::printf("render of cam_1, volume against atlas: %.2f dB\n", psnr);
  EXPECT_GT(psnr, 30.0);
  // Bad combinations: one line, nothing written.
  test::expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, f.dir + "/x.mtex") + " --texture-space voxels"),
                             "--texture-space must be atlas or volume", f.dir + "/x.mtex");
  test::expect_clean_failure(
      test::run_command(bake_cmd(f, f.proxy, f.cameras, f.dir + "/x.mtex") + " --texture-space volume --relief auto"),
      "--relief auto needs --texture-space atlas", f.dir + "/x.mtex");
}

// A volume asset plays on any mesh of its surface (`render --mesh`, `machtex-play --mesh`): the
// plane proxy cut 16 times finer draws the frame the proxy draws; an atlas asset, a mesh file that
// is not one and a negative reach are refused with one line.
TEST(BakeCommand, AVolumeAssetPlaysOnAnotherMeshOfItsSurface) {
  Fixture f = make_capture();
  const std::string volume = f.dir + "/volume.mtex", atlas = f.dir + "/atlas.mtex";
  auto r = test::run_command(bake_cmd(f, f.proxy, f.cameras, volume) + " --texture-space volume");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_command(bake_cmd(f, f.proxy, f.cameras, atlas));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto proxy = read_obj(f.proxy);
  ASSERT_TRUE(proxy) << proxy.message();
  const Mesh fine = refine_uniform(*proxy, 16);
  ASSERT_TRUE(write_mesh(f.dir + "/fine.ply", fine));
  ASSERT_TRUE(write_obj(f.dir + "/fine.obj", fine));
  const std::string render = std::string(MACHTEX_TOOL) + " render " + volume + " --cameras " + f.cameras +
                             " --camera cam_1 --mode fdi --out ";
  const std::string play = std::string(MACHTEX_PLAYER) + " " + volume + " --cameras " + f.cameras +
                           " --camera cam_1 --mode fdi --out ";
  r = test::run_command(render + f.dir + "/own");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_command(render + f.dir + "/fine_render --mesh " + f.dir + "/fine.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(" on " + f.dir + "/fine.ply"), std::string::npos) << r.out;
  r = test::run_command(play + f.dir + "/fine_play --mesh " + f.dir + "/fine.obj");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("drawn on " + f.dir + "/fine.obj (" + std::to_string(fine.triangle_count()) + " triangles)"),
            std::string::npos) << r.out;
  auto own = read_image_linear(f.dir + "/own/cam_1.png", 3);
  ASSERT_TRUE(own) << own.message();
  for (const char* which : {"fine_render", "fine_play"}) {
    auto img = read_image_linear(f.dir + "/" + which + "/cam_1.png", 3);
    ASSERT_TRUE(img) << img.message();
    ASSERT_EQ(img->pixels.size(), own->pixels.size());
    int worst = 0;  // in 8-bit steps of the sRGB files
    for (size_t i = 0; i < own->pixels.size(); ++i)
      worst = std::max(worst, int(std::lround(255.0 * std::abs(double(own->pixels[i]) - double(img->pixels[i])))));
    EXPECT_LE(worst, 1) << which;
  }
  // The mesh drawn is the one given: the left half of the plane leaves the right half black.
  ASSERT_TRUE(write_obj(f.dir + "/left.obj", test::textured_plane(-1.f, 2.f, 3.f)));
  r = test::run_command(play + f.dir + "/left --mesh " + f.dir + "/left.obj");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto left = read_image_linear(f.dir + "/left/cam_1.png", 3);
  ASSERT_TRUE(left) << left.message();
  auto lit = [](const Image& im) {
    size_t n = 0;
    for (size_t p = 0; p < im.pixel_count(); ++p) n += im.pixels[3 * p] + im.pixels[3 * p + 1] + im.pixels[3 * p + 2] > 0.f;
    return n;
  };
  EXPECT_GT(lit(*own), 0u);
  EXPECT_LT(double(lit(*left)), 0.7 * double(lit(*own)));
  auto expect_refused = [&](const std::string& command, const std::string& needle, const std::string& out) {
    test::expect_clean_failure(test::run_command(command), needle, out);
  };
  expect_refused(std::string(MACHTEX_TOOL) + " render " + atlas + " --cameras " + f.cameras + " --mesh " + f.dir +
                     "/fine.ply --out " + f.dir + "/x1",
                 "only a volume asset plays on another mesh", f.dir + "/x1");
  expect_refused(std::string(MACHTEX_PLAYER) + " " + atlas + " --cameras " + f.cameras + " --mode fdi --mesh " + f.dir +
                     "/fine.obj --out " + f.dir + "/x2",
                 "only a volume asset plays on another mesh", f.dir + "/x2");
  expect_refused(play + f.dir + "/x3 --mesh " + f.dir + "/fine.ply", "fine.ply: not an .obj file", f.dir + "/x3");
  expect_refused(render + f.dir + "/x4 --mesh " + f.dir + "/missing.obj", "missing.obj", f.dir + "/x4");
  expect_refused(render + f.dir + "/x5 --volume-reach -1", "--volume-reach must be a finite number >= 0", f.dir + "/x5");
  expect_refused(play + f.dir + "/x6 --volume-reach nan", "--volume-reach", f.dir + "/x6");
}

TEST(BakeCommand, GeneratedAtlasOnSeveralPages) {
  Fixture f = make_capture();
  // Four separate strips of the plane: four charts of about 30 x 100 texels, which do not all
  // fit one 128 x 128 page.
  Mesh strips;
  for (int k = 0; k < 4; ++k) {
    const Mesh q = test::textured_plane(-1.f + float(k), 0.9f, 3.f);
    for (uint32_t i : q.indices) strips.indices.push_back(i + uint32_t(strips.positions.size()));
    strips.positions.insert(strips.positions.end(), q.positions.begin(), q.positions.end());
  }
  const std::string proxy = f.dir + "/strips.obj";
  ASSERT_TRUE(write_obj(proxy, strips));
  const std::string out = f.dir + "/paged.mtex";
  auto r = test::run_command(bake_cmd(f, proxy, f.cameras, out) + " --texel-size 0.03 --max-size 128 --padding 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto asset = Asset::read(out);
  ASSERT_TRUE(asset) << asset.message();
  const AssetView& v = asset->view();
  EXPECT_GE(v.pages, 2u);
  EXPECT_NE(r.out.find(std::to_string(v.pages) + " pages"), std::string::npos) << r.out;
  EXPECT_LE(v.atlas_width, 128u);
  EXPECT_LE(v.atlas_height / v.pages, 128u);
  EXPECT_FALSE(v.gutter.empty());
  EXPECT_NE(std::find_if(v.bake_options.begin(), v.bake_options.end(),
                         [](const auto& kv) { return kv.first == "uvs" && kv.second == "generated"; }),
            v.bake_options.end());
}

TEST(BakeCommand, BadAtlasOptions) {
  Fixture f = make_capture();
  const std::string out = f.dir + "/out.mtex";
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out) + " --padding -1"), "--padding", out);
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out) + " --max-size 0"), "--max-size", out);
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out) + " --uv sometimes"), "--uv", out);
  // A chart larger than a page at the texel size.
  expect_clean_failure(
      test::run_command(bake_cmd(f, f.proxy, f.cameras, out) + " --uv generate --texel-size 0.01 --max-size 16"),
      "page", out);
}

TEST(BakeCommand, MasksExcludeWhatTheyCoverAndBadMasksFailCleanly) {
  Fixture f = make_capture();
  fs::create_directories(f.dir + "/masks");
  for (const Camera& c : f.cams) {
    Image m(c.width, c.height, 1, 1.f);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width / 3; ++x) m.at(x, y) = 0.f;  // the left third occluded
    ASSERT_TRUE(write_image_linear(f.dir + "/masks/" + c.name + ".png", m));
  }
  const std::string plain = f.dir + "/plain.mtex", masked = f.dir + "/masked.mtex";
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, f.cameras, plain)).exit_code, 0);
  auto r = test::run_command(bake_cmd(f, f.proxy, f.cameras, masked) + " --masks " + f.dir + "/masks");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto a = Asset::read(plain), b = Asset::read(masked);
  ASSERT_TRUE(a) << a.message();
  ASSERT_TRUE(b) << b.message();
  EXPECT_LT(double(b->view().sample_count()), 0.85 * double(a->view().sample_count()));
  bool noted = false;
  for (const auto& kv : b->view().bake_options) noted = noted || (kv.first == "masks" && kv.second == "per photo");
  EXPECT_TRUE(noted);

  const std::string out = f.dir + "/bad.mtex";
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out) + " --masks " + f.dir + "/nowhere"),
                       "no such mask folder", out);
  ASSERT_TRUE(write_image_linear(f.dir + "/masks/" + f.cams[1].name + ".png", Image(10, 10, 1, 1.f)));
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out) + " --masks " + f.dir + "/masks"),
                       "10x10", out);
  fs::remove(f.dir + "/masks/" + f.cams[1].name + ".png");
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out) + " --masks " + f.dir + "/masks"),
                       "mask of camera 'cam_1'", out);
}

// A photo's alpha channel is its mask: the bake of RGBA photos whose left third is transparent
// equals, byte for byte, the bake of the RGB photos with that mask from a folder; --alpha ignore
// bakes them as if opaque; a mask folder and alpha combine.
TEST(BakeCommand, AlphaChannelsMaskThePhotos) {
  Fixture f = make_capture();
  fs::create_directories(f.dir + "/masks");
  fs::create_directories(f.dir + "/rgba");
  std::vector<Camera> rgba = f.cams;
  for (Camera& c : rgba) {
    auto rgb = read_image_linear(c.image, 3);
    ASSERT_TRUE(rgb) << rgb.message();
    Image m(c.width, c.height, 1, 1.f), with_alpha(c.width, c.height, 4);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        const bool occluded = x < c.width / 3;
        m.at(x, y) = occluded ? 0.f : 1.f;
        for (int k = 0; k < 3; ++k) with_alpha.at(x, y, k) = rgb->at(x, y, k);
        with_alpha.at(x, y, 3) = occluded ? 0.f : 1.f;
      }
    ASSERT_TRUE(write_image_linear(f.dir + "/masks/" + c.name + ".png", m));
    c.image = f.dir + "/rgba/" + c.name + ".png";
    ASSERT_TRUE(write_image_linear(c.image, with_alpha));
  }
  const std::string rgba_cameras = f.dir + "/rgba_cameras.json";
  ASSERT_TRUE(write_camera_json(rgba_cameras, rgba));
  const std::string by_folder = f.dir + "/folder.mtex", by_alpha = f.dir + "/alpha.mtex";
  const std::string plain = f.dir + "/plain.mtex", ignored = f.dir + "/ignored.mtex", both = f.dir + "/both.mtex";
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, f.cameras, by_folder) + " --masks " + f.dir + "/masks").exit_code, 0);
  auto r = test::run_command(bake_cmd(f, f.proxy, rgba_cameras, by_alpha) + " --json " + f.dir + "/alpha.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("masks: 3 from the photos' alpha channels"), std::string::npos) << r.out;
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, f.cameras, plain)).exit_code, 0);
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, rgba_cameras, ignored) + " --alpha ignore").exit_code, 0);
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, rgba_cameras, both) + " --masks " + f.dir + "/masks").exit_code, 0);
  // The assets differ in the photo paths they record; their texels and samples must not.
  auto tables = [](const std::string& path) {
    auto a = Asset::read(path);
    EXPECT_TRUE(a) << path << ": " << a.message();
    std::vector<uint8_t> out;
    if (!a) return out;
    auto append = [&out](const auto& span) {
      const uint8_t* b = reinterpret_cast<const uint8_t*>(span.data);
      out.insert(out.end(), b, b + span.size * sizeof(*span.data));
    };
    append(a->view().texels);
    append(a->view().sample_offsets);
    append(a->view().samples8);
    return out;
  };
  EXPECT_EQ(tables(by_alpha), tables(by_folder));
  EXPECT_EQ(tables(both), tables(by_folder));
  EXPECT_EQ(tables(ignored), tables(plain));
  EXPECT_NE(tables(by_alpha), tables(plain));
  auto json = read_text_file(f.dir + "/alpha.json");
  ASSERT_TRUE(json);
  EXPECT_NE(json->find("\"from_alpha\": 3"), std::string::npos) << *json;
  const std::string out = f.dir + "/bad.mtex";
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, rgba_cameras, out) + " --alpha sometimes"),
                       "--alpha must be auto or ignore", out);
}

TEST(BakeCommand, ImagesFolderReplacesTheCamerasPhotoFolders) {
  // The photos moved to another folder: --images finds them there by file name, and the asset is
  // the one baked from the original paths; a folder that does not exist is one clear error.
  Fixture f = make_capture();
  fs::rename(f.dir + "/photos", f.dir + "/moved");
  const std::string out = f.dir + "/moved.mtex";
  auto r = test::run_command(bake_cmd(f, f.proxy, f.cameras, out) + " --images " + f.dir + "/moved");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto moved = Asset::read(out);
  ASSERT_TRUE(moved) << moved.message();
  fs::rename(f.dir + "/moved", f.dir + "/photos");
  const std::string plain = f.dir + "/plain.mtex";
  r = test::run_command(bake_cmd(f, f.proxy, f.cameras, plain));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto original = Asset::read(plain);
  ASSERT_TRUE(original) << original.message();
  ASSERT_EQ(moved->view().samples8.size, original->view().samples8.size);
  EXPECT_EQ(0, std::memcmp(moved->view().samples8.data, original->view().samples8.data,
                           moved->view().samples8.size * sizeof(Sample8)));
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, f.dir + "/none.mtex") + " --images " + f.dir +
                                         "/nowhere"),
                       "--images: " + f.dir + "/nowhere: no such image folder", f.dir + "/none.mtex");
}

TEST(BakeCommand, MissingPhoto) {
  Fixture f = make_capture();
  fs::remove(f.cams[1].image);
  const std::string out = f.dir + "/out.mtex";
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out)), "cam_1.png: no such file", out);
}

TEST(BakeCommand, UnreadablePhoto) {
  Fixture f = make_capture();
  std::ofstream(f.cams[0].image) << "this is not a PNG file";
  const std::string out = f.dir + "/out.mtex";
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out)), "cam_0.png", out);
}

TEST(BakeCommand, PhotoSizeDisagreesWithItsCamera) {
  Fixture f = make_capture();
  ASSERT_TRUE(write_image_linear(f.cams[2].image, Image(50, 40, 3, 0.5f)));
  const std::string out = f.dir + "/out.mtex";
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, f.cameras, out)), "50x40", out);
}

TEST(BakeCommand, MalformedCameraFiles) {
  Fixture f = make_capture();
  auto text = read_text_file(f.cameras);
  ASSERT_TRUE(text);
  struct Case {
    std::string name, from, to, needle;
  };
  // Edits of the first occurrence of `from` in the camera file.
  const std::vector<Case> cases = {
      {"missing_key", "\"width\"", "\"wide\"", "missing key 'width'"},
      {"wrong_type", "\"height\": 72", "\"height\": \"72\"", "'height' must be an integer"},
      {"nan", "\"t\": [", "\"t\": [NaN, ", "not valid JSON"},
      {"truncated", "}", "", "not valid JSON"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::string edited = *text;
    const size_t at = edited.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    edited.replace(at, c.from.size(), c.to);
    const std::string path = f.dir + "/cameras_" + c.name + ".json";
    ASSERT_TRUE(write_file_atomically(path, edited));
    const std::string out = f.dir + "/out_" + c.name + ".mtex";
    auto r = test::run_command(bake_cmd(f, f.proxy, path, out));
    expect_clean_failure(r, c.needle, out);
    EXPECT_NE(r.err.find(path), std::string::npos) << "the error should name the file: " << r.err;
  }
}

// The issue's bad input for foreign camera files, through `machtex bake`: a camera naming a
// missing image, an unsupported COLMAP camera model, a transforms.json without intrinsics, and
// images of different sizes under one COLMAP camera.
TEST(BakeCommand, ForeignCameraFilesFailCleanly) {
  Fixture f = make_capture();
  const std::string out = f.dir + "/out.mtex";
  const std::string colmap = f.dir + "/sparse";
  ASSERT_TRUE(write_cameras(colmap, f.cams, "colmap"));
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, colmap, out)).exit_code, 0) << "the COLMAP model bakes";
  fs::remove(out);

  // The same model with one photo gone.
  const std::string moved = f.dir + "/cam_1_elsewhere.png";
  fs::rename(f.cams[1].image, moved);
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, colmap, out)), "cam_1.png: no such file", out);
  fs::rename(moved, f.cams[1].image);

  // A fisheye camera model (the images file still names cameras 1-3).
  const std::string bad_model = f.dir + "/fisheye";
  fs::create_directories(bad_model);
  fs::copy_file(colmap + "/images.txt", bad_model + "/images.txt");
  std::string fisheye;
  for (int id = 1; id <= 3; ++id) fisheye += std::to_string(id) + " OPENCV_FISHEYE 96 72 80 80 48 36 0 0 0 0\n";
  ASSERT_TRUE(write_file_atomically(bad_model + "/cameras.txt", fisheye));
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, bad_model, out)), "OPENCV_FISHEYE is not supported", out);

  // transforms.json without intrinsics.
  const std::string nerf = f.dir + "/transforms.json";
  ASSERT_TRUE(write_file_atomically(nerf, R"({"w": 96, "h": 72, "frames": [{"file_path": "photos/cam_0.png",
      "transform_matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 5], [0, 0, 0, 1]]}]})"));
  expect_clean_failure(test::run_command(bake_cmd(f, f.proxy, nerf, out)), "no intrinsics", out);

  // Two photos of different sizes sharing COLMAP camera 1.
  const std::string mixed = f.dir + "/mixed";
  fs::create_directories(mixed);
  fs::copy_file(f.cams[0].image, mixed + "/cam_0.png");  // the model's folder holds its images
  ASSERT_TRUE(write_image_linear(mixed + "/small.png", Image(48, 36, 3, 0.5f)));
  ASSERT_TRUE(write_file_atomically(mixed + "/cameras.txt", "1 PINHOLE 96 72 80 80 48 36\n"));
  ASSERT_TRUE(write_file_atomically(mixed + "/images.txt",
                                    "1 1 0 0 0 0 0 5 1 cam_0.png\n\n2 1 0 0 0 0.1 0 5 1 small.png\n\n"));
  auto r = test::run_command(bake_cmd(f, f.proxy, mixed, out) + " --camera-format colmap");
  expect_clean_failure(r, "mixed image sizes under camera 1", out);
  EXPECT_NE(r.err.find("small.png is 48x36"), std::string::npos) << r.err;
}

TEST(BakeCommand, RotationThatIsNotOrthonormal) {
  Fixture f = make_capture();
  std::vector<Camera> cams = f.cams;
  cams[1].R[0][0] *= 2.5;
  const std::string path = f.dir + "/skewed.json";
  ASSERT_TRUE(write_camera_json(path, cams));
  const std::string out = f.dir + "/out.mtex";
  auto r = test::run_command(bake_cmd(f, f.proxy, path, out));
  expect_clean_failure(r, "R is not orthonormal", out);
  EXPECT_NE(r.err.find("cam_1"), std::string::npos) << r.err;
}

TEST(BakeCommand, MissingEmptyOrUnknownProxy) {
  Fixture f = make_capture();
  const std::string out = f.dir + "/out.mtex";
  expect_clean_failure(test::run_command(bake_cmd(f, f.dir + "/nothing.obj", f.cameras, out)), "no such file", out);
  ASSERT_TRUE(write_file_atomically(f.dir + "/empty.obj", std::string("# nothing here\n")));
  expect_clean_failure(test::run_command(bake_cmd(f, f.dir + "/empty.obj", f.cameras, out)), "empty.obj", out);
  ASSERT_TRUE(write_file_atomically(f.dir + "/faceless.obj", std::string("v 0 0 0\nv 1 0 0\nv 0 1 0\n")));
  expect_clean_failure(test::run_command(bake_cmd(f, f.dir + "/faceless.obj", f.cameras, out)), "no faces", out);
  ASSERT_TRUE(write_file_atomically(f.dir + "/mesh.xyz", std::string("1 2 3\n")));
  expect_clean_failure(test::run_command(bake_cmd(f, f.dir + "/mesh.xyz", f.cameras, out)), "unknown mesh format", out);
}

TEST(BakeCommand, ProxyNoCameraSees) {
  Fixture f = make_capture();
  Mesh far = test::textured_plane(-1.f, 4.f, 3.f);
  for (auto& p : far.positions) p.x += 500.f;
  ASSERT_TRUE(write_obj(f.dir + "/far.obj", far));
  const std::string out = f.dir + "/out.mtex";
  expect_clean_failure(test::run_command(bake_cmd(f, f.dir + "/far.obj", f.cameras, out)), "no camera sees", out);
}

TEST(RenderCommand, TruncatedCorruptAndNewerAssets) {
  Fixture f = make_capture();
  const std::string good = f.dir + "/plane.mtex";
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, f.cameras, good)).exit_code, 0);
  auto bytes = read_file(good);
  ASSERT_TRUE(bytes);
  struct Case {
    std::string name, needle;
    std::vector<uint8_t> data;
  };
  std::vector<Case> cases;
  cases.push_back({"truncated", "truncated", std::vector<uint8_t>(bytes->begin(), bytes->begin() + bytes->size() / 2)});
  std::vector<uint8_t> corrupt = *bytes;
  corrupt[corrupt.size() - 100] ^= 0x5a;
  cases.push_back({"corrupt", "checksum", corrupt});
  std::vector<uint8_t> newer = *bytes;
  newer[8] = 99;  // version field; then fix the header checksum so the version check is reached
  const uint32_t crc = crc32(newer.data(), 60);
  std::memcpy(newer.data() + 60, &crc, 4);
  cases.push_back({"newer", "newer than this reader", newer});
  cases.push_back({"empty", "truncated", {}});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = f.dir + "/" + c.name + ".mtex";
    ASSERT_TRUE(write_file_atomically(path, c.data.data(), c.data.size()));
    const std::string out = f.dir + "/render_" + c.name;
    auto r = test::run_command(std::string(MACHTEX_TOOL) + " render " + path + " --cameras " + f.cameras +
                               " --mode fdi --out " + out);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(line_count(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST(InfoCommand, SummarisesAnAssetAndItsHoles) {
  Fixture f = make_capture();
  const std::string asset = f.dir + "/plane.mtex";
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, f.cameras, asset)).exit_code, 0);
  auto r = test::run_command(std::string(MACHTEX_TOOL) + " info " + asset + " --json " + f.dir + "/info.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"atlas", "cameras", "samples", "holes"}) EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  std::ifstream in(f.dir + "/info.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  auto a = Asset::read(asset);
  ASSERT_TRUE(a.is_ok());
  EXPECT_EQ(j["holes"]["unseen_texels"].get<size_t>(), unseen_texel_count(a->view()));
  expect_clean_failure(test::run_command(std::string(MACHTEX_TOOL) + " info " + f.dir + "/missing.mtex"), "no such file", "");
}

// OpenImageIO is a plugin (runtime/io/detail/image_plugin.h) loaded on the first image read or
// write: with MACHTEX_IMAGE_PLUGIN naming a file that is not there, or a library that is not the
// plugin, the commands that touch no image work, and one that writes images says why it cannot,
// in one line naming the file.
TEST(ImagePlugin, LoadedOnlyWhenAnImageIsReadOrWritten) {
  Fixture f = make_capture();
  const std::string asset = f.dir + "/plane.mtex";
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, f.cameras, asset)).exit_code, 0);
  const std::string missing = f.dir + "/no-such-plugin.so";
  const std::string not_plugin = std::string(MACHTEX_BINARY_DIR) + "/runtime/libmachtex_runtime.so";
  ASSERT_TRUE(fs::exists(not_plugin));
  const std::string tool = std::string(MACHTEX_TOOL);
  for (const std::string& plugin : {missing, not_plugin}) {
    SCOPED_TRACE(plugin);
    const std::string env = "MACHTEX_IMAGE_PLUGIN=" + plugin + " ";
    auto info = test::run_command(env + tool + " info " + asset);
    EXPECT_EQ(info.exit_code, 0) << info.err;
    auto exported = test::run_command(env + tool + " export " + asset + " --out " + f.dir + "/web --force");
    EXPECT_EQ(exported.exit_code, 0) << exported.err;
    auto render = test::run_command(env + tool + " render " + asset + " --cameras " + f.cameras + " --mode fdi --out " +
                                    f.dir + "/render");
    EXPECT_NE(render.exit_code, 0);
    EXPECT_EQ(line_count(render.err), 1) << render.err;
    EXPECT_NE(render.err.find(".png: image files: "), std::string::npos) << render.err;
    EXPECT_NE(render.err.find(plugin), std::string::npos) << render.err;
    EXPECT_NE(render.err.find(plugin == missing ? "cannot load the image plugin" : "is not this build's image plugin"),
              std::string::npos)
        << render.err;
  }
  // Without the variable the plugin beside libmachtex_runtime_io.so writes the frames.
  auto render = test::run_command(tool + " render " + asset + " --cameras " + f.cameras + " --mode fdi --out " + f.dir +
                                  "/render");
  EXPECT_EQ(render.exit_code, 0) << render.err;
}

TEST(RenderCommand, BadBlendOptions) {
  Fixture f = make_capture();
  const std::string asset = f.dir + "/plane.mtex";
  ASSERT_EQ(test::run_command(bake_cmd(f, f.proxy, f.cameras, asset)).exit_code, 0);
  const std::string render = std::string(MACHTEX_TOOL) + " render " + asset + " --cameras " + f.cameras;
  const std::string out = f.dir + "/render";
  expect_clean_failure(test::run_command(render + " --mode blurry --out " + out),
                       "--mode must be one of nearest, linear, fdi, fdi-paper", out);
  expect_clean_failure(test::run_command(render + " --k 17 --out " + out), "--k must be between 1 and 16", out);
  expect_clean_failure(test::run_command(render + " --weights buehler --out " + out), "--weights must be", out);
  expect_clean_failure(test::run_command(render + " --fdi-width -1 --out " + out), "--fdi-width", out);
  expect_clean_failure(test::run_command(render + " --seams wavy --out " + out), "--seams must be one of none, smooth, cut", out);
  expect_clean_failure(test::run_command(render + " --mode nearest --seams cut --out " + out), "needs --mode fdi", out);
  expect_clean_failure(test::run_command(render + " --seams smooth --seam-radius 99 --out " + out), "--seam-radius", out);
  expect_clean_failure(test::run_command(render + " --holes maybe --out " + out), "--holes must be fill or flag", out);
  // render has no state between views: no temporal flags.
  expect_clean_failure(test::run_command(render + " --seams smooth --temporal on --out " + out), "--temporal", out);
  auto r = test::run_command(render + " --mode fdi-paper --k 3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out + "/" + f.cams[0].name + ".png"));
  r = test::run_command(render + " --seams cut --t-n-cameras 3 --out " + out + "_cut");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("fdi+cut"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out + "_cut/" + f.cams[0].name + ".png"));
}

}  // namespace
}  // namespace machtex
