// The volumetric texture space from a level set and the meshes it plays on: `machtex bake
// --texture-space volume` of a sphere's level set (.vdb) reads its voxels from the grid with no
// mesh, their colours those painted on the sphere and their normals radial; `machtex mesh` makes
// the other meshes (decimated, refined) and refuses what it cannot.

#include <gtest/gtest.h>

#include <cmath>

#include "bake/bake_fixture.h"
#include "common/mesh_generators.h"
#include "common/test_util.h"
#include "geometry/mesh_io.h"
#include "geometry/volume.h"
#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"
#include "runtime/voxel_index.h"

namespace machtex {
namespace {

// The paint on the unit sphere: smooth, so that a texel's colour is its point's.
glm::vec3 paint(const glm::dvec3& p) {
  const glm::dvec3 n = glm::normalize(p);
  return glm::vec3(0.5 + 0.35 * n.x, 0.5 + 0.35 * n.y, 0.45 + 0.3 * n.z);
}

TEST(VolumeBake, ALevelSetsVoxelsCarryThePaintOfItsSurface) {
  const std::string dir = test::scratch_dir();
  const std::string ball = dir + "/ball.vdb";
  ASSERT_TRUE(write_level_set(ball, test::sphere(5, 1.f), 0.02f, "ball"));
  std::vector<Camera> cams;
  for (int i = 0; i < 6; ++i) {
    const double az = 2.0 * M_PI * i / 6.0, el = (i % 2 ? 0.4 : -0.3);
    const glm::dvec3 eye(4.0 * std::cos(az) * std::cos(el), 4.0 * std::sin(az) * std::cos(el), 4.0 * std::sin(el));
    Camera c = look_at_camera("cam_" + std::to_string(i), 96, 96, 40.0, eye, glm::dvec3(0), glm::dvec3(0, 0, 1));
    c.image = dir + "/" + c.name + ".png";
    const Image photo = test::photograph(c, [](const glm::dvec3& o, const glm::dvec3& d, glm::vec3& v) {
      const double b = glm::dot(o, d), disc = b * b - (glm::dot(o, o) - 1.0);  // |d| = 1
      if (disc < 0) return false;
      v = paint(o + (-b - std::sqrt(disc)) * d);
      return true;
    });
    ASSERT_TRUE(write_image_linear(c.image, photo));
    cams.push_back(c);
  }
  ASSERT_TRUE(write_camera_json(dir + "/cameras.json", cams));
  const std::string out = dir + "/ball.mtex";
  const auto r = test::run_command(std::string(MACHTEX_TOOL) + " bake --proxy " + ball + " --cameras " + dir +
                                   "/cameras.json --texture-space volume --texel-size 0.04 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("the level set's surface voxels"), std::string::npos) << r.out;
  auto asset = Asset::read(out);
  ASSERT_TRUE(asset) << asset.message();
  const AssetView& v = asset->view();
  ASSERT_TRUE(v.is_volume());
  // A sphere of radius 1 at 0.04 m: about 1.19 voxels per voxel_size^2 of its area.
  const double per_area = double(v.texels.size) * 0.04 * 0.04 / (4.0 * M_PI);
  EXPECT_GT(per_area, 1.05);
  EXPECT_LT(per_area, 1.35);
  // Each voxel measured in the view of the camera that faces it most (its blend there).
  std::vector<ViewTexture> views(cams.size());
  for (size_t c = 0; c < cams.size(); ++c) blend_view(v, glm::vec3(cams[c].center()), BlendOptions{}, &views[c]);
  double err = 0;
  size_t seen = 0, belt = 0;
  for (size_t k = 0; k < v.texels.size; ++k) {
    const TexelRecord& rec = v.texels[k];
    const glm::dvec3 p(rec.position[0], rec.position[1], rec.position[2]);
    EXPECT_NEAR(glm::length(p), 1.0, 0.01);
    EXPECT_GT(glm::dot(glm::dvec3(decode_normal_oct(rec.normal)), glm::normalize(p)), 0.99);
    size_t facing = 0;
    for (size_t c = 1; c < cams.size(); ++c)
      if (glm::dot(glm::normalize(cams[c].center() - p), p) > glm::dot(glm::normalize(cams[facing].center() - p), p)) facing = c;
    const ViewTexture& t = views[facing];
    if (t.state[rec.texel] != ViewTexture::kSeen) continue;
    ++seen;
    const glm::vec3 want = paint(p);
    // The caps are seen only near the photos' silhouettes, where the frequency split blurs the
    // black background in: the colours are measured on the belt the cameras face.
    if (std::abs(p.z) > 0.5) continue;
    ++belt;
    for (int c = 0; c < 3; ++c) err += std::abs(double(t.rgb[3 * rec.texel + size_t(c)]) - double(want[c]));
  }
  EXPECT_GT(double(seen), 0.9 * double(v.texels.size));  // six cameras around see nearly all of it
  const double mean = err / (3.0 * double(std::max<size_t>(belt, 1)));
  std::printf("level-set ball: %zu voxels (%.2f per voxel_size^2), %zu seen; over %zu on |z| <= 0.5, mean |colour - "
              "paint| %.4f\n", v.texels.size, per_area, seen, belt, mean);
  EXPECT_GT(belt, v.texels.size / 3);
  EXPECT_LT(mean, 0.005);

  // The asset drawn on a decimated mesh of the ball (a quarter of the grid's mesh's triangles)
  // shows the frame its own mesh shows, but along the silhouette the coarser polygon moves.
  const std::string tool = std::string(MACHTEX_TOOL);
  auto m = test::run_command(tool + " mesh " + ball + " --decimate 0.25 --out " + dir + "/lod.obj");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const std::string render = tool + " render " + out + " --cameras " + dir + "/cameras.json --camera cam_1 --mode fdi --out ";
  auto a = test::run_command(render + dir + "/own");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  auto b = test::run_command(render + dir + "/lod --mesh " + dir + "/lod.obj");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  auto own = read_image_linear(dir + "/own/cam_1.png", 3), lod = read_image_linear(dir + "/lod/cam_1.png", 3);
  auto own_cov = read_image_linear(dir + "/own/cam_1_coverage.png", 1), lod_cov = read_image_linear(dir + "/lod/cam_1_coverage.png", 1);
  ASSERT_TRUE(own && lod && own_cov && lod_cov);
  double se = 0;
  size_t both = 0, either = 0;
  for (size_t p = 0; p < own_cov->pixels.size(); ++p) {
    const bool in_a = own_cov->pixels[p] > 0.5f, in_b = lod_cov->pixels[p] > 0.5f;
    either += in_a || in_b;
    if (!(in_a && in_b)) continue;
    ++both;
    for (int c = 0; c < 3; ++c) {
      const double d = double(own->pixels[3 * p + c]) - double(lod->pixels[3 * p + c]);
      se += d * d;
    }
  }
  ASSERT_GT(both, 1000u);
  const double psnr = 10.0 * std::log10(3.0 * double(both) / std::max(se, 1e-12));
  std::printf("level-set ball on a decimated mesh: %.1f dB over %zu pixels both cover (%.3f of either)\n", psnr, both,
              double(both) / double(either));
  EXPECT_GT(psnr, 35.0);
  EXPECT_GT(double(both) / double(either), 0.95);
}

TEST(MeshCommand, DecimatesRefinesAndRefusesWithOneLine) {
  const std::string dir = test::scratch_dir();
  ASSERT_TRUE(write_mesh(dir + "/ball.obj", test::sphere(4, 1.f)));
  const std::string tool = std::string(MACHTEX_TOOL) + " mesh " + dir + "/ball.obj";
  auto r = test::run_command(tool + " --decimate 0.1 --out " + dir + "/lod.ply");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto lod = read_mesh(dir + "/lod.ply");
  ASSERT_TRUE(lod) << lod.message();
  const size_t full = test::sphere(4, 1.f).triangle_count();
  EXPECT_NEAR(double(lod->triangle_count()), 0.1 * double(full), 0.02 * double(full));
  for (const glm::vec3& p : lod->positions) EXPECT_NEAR(glm::length(p), 1.f, 0.03f);
  r = test::run_command(tool + " --refine 3 --out " + dir + "/fine.obj");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto fine = read_mesh(dir + "/fine.obj");
  ASSERT_TRUE(fine) << fine.message();
  EXPECT_EQ(fine->triangle_count(), 9 * full);
  test::expect_clean_failure(test::run_command(tool + " --decimate 0.5 --refine 2 --out " + dir + "/x.obj"),
                             "exclude each other", dir + "/x.obj");
  test::expect_clean_failure(test::run_command(tool + " --decimate 1.5 --out " + dir + "/x.obj"), "(0, 1]",
                             dir + "/x.obj");
  test::expect_clean_failure(test::run_command(tool + " --out " + dir + "/x.png"), "--out must end in", dir + "/x.png");
  test::expect_clean_failure(test::run_command(std::string(MACHTEX_TOOL) + " mesh " + dir + "/none.obj --out " + dir +
                                               "/x.obj"),
                             "none.obj", dir + "/x.obj");
}

}  // namespace
}  // namespace machtex
