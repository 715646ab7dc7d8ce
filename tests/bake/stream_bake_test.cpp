// Large photo sets: the banded frequency split, photos read through the image cache and the
// camera-major streamed bake each give exactly what the whole-image, all-in-memory path gives,
// and the free-space check fails up front.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "atlas/atlas.h"
#include "bake/bake_fixture.h"
#include "bake/baker.h"
#include "bake/frequency_split.h"
#include "bake/photo_cache.h"
#include "bake/photos.h"
#include "bake/pipeline.h"
#include "common/test_util.h"
#include "runtime/asset.h"
#include "runtime/io/image_io.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;

// Sharp-edged blocks, a few lines close together and noise: edges everywhere, some of them on
// band borders for any band height.
Image edgy_photo(int w, int h, uint32_t seed) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint32_t s = uint32_t((x / 13) * 73856093u) ^ uint32_t((y / 11) * 19349663u) ^ seed;
      s = s * 1664525u + 1013904223u;
      float v = 0.1f + 0.8f * float(s >> 8) / float(1 << 24);
      if (y % 32 == 0 || y % 32 == 31 || x % 29 == 0) v = 0.95f;
      uint32_t n = uint32_t(x) * 2654435761u ^ uint32_t(y) * 40503u ^ seed;
      n = n * 1664525u + 1013904223u;
      v += 0.04f * (float(n >> 8) / float(1 << 24) - 0.5f);
      img.set_rgb(x, y, glm::vec3(v, 0.7f * v + 0.1f, 0.4f * v + 0.05f));
    }
  return img;
}

std::vector<float> whole_image_split(const Image& img, const SplitOptions& o) {
  auto split = frequency_split(img, o);
  EXPECT_TRUE(split) << split.message();
  return interleave(*split).tn_tm;
}

std::vector<float> banded_split(const Image& img, const SplitOptions& o, int band_rows, int* reads = nullptr) {
  std::vector<float> out(img.pixel_count() * 6, -1.f);
  Status s = frequency_split_rows(
      img.width, img.height,
      [&](int y0, int y1, float* rgb) {
        if (reads) ++*reads;
        std::memcpy(rgb, img.row(y0), size_t(y1 - y0) * img.width * 3 * sizeof(float));
        return Status::ok();
      },
      o, out.data(), band_rows);
  EXPECT_TRUE(s) << s.message();
  return out;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(FrequencySplitRows, EqualsTheWholeImageSplitBitForBit) {
  SplitOptions narrow;
  narrow.sigma_e = 0.8f;
  narrow.sigma_g = 2.f;
  narrow.region_radius = 3.f;
  narrow.feather = 1.5f;
  SplitOptions wide;
  wide.sigma_e = 2.5f;
  wide.sigma_g = 7.f;
  wide.edge_threshold = 0.005f;
  SplitOptions viewing;
  viewing.pixels_per_degree = 40.f;
  viewing.cutoff_cycles_per_degree = 8.f;
  int cases = 0;
  for (const SplitOptions& o : {SplitOptions{}, narrow, wide, viewing})
    for (auto [w, h] : {std::pair{160, 420}, std::pair{97, 333}})
      for (int band : {1, 7, 32, 61}) {
        const Image img = edgy_photo(w, h, uint32_t(w * 31 + band));
        int reads = 0;
        const std::vector<float> bands = banded_split(img, o, band, &reads);
        EXPECT_TRUE(same_bits(bands, whole_image_split(img, o)))
            << w << "x" << h << " band " << band << " sigma_g " << o.sigma_g;
        if (h > band + 2 * split_band_margin(o)) {
          EXPECT_GT(reads, 1) << "not split in bands";
        }
        ++cases;
      }
  EXPECT_EQ(cases, 32);
}

TEST(FrequencySplitRows, SmallOrNarrowPhotosAreSplitWholeAndErrorsPassThrough) {
  // Narrower than the blur's radius: the whole-image split (its kernels are capped by the size).
  const Image thin = edgy_photo(12, 500, 7u);
  int reads = 0;
  EXPECT_TRUE(same_bits(banded_split(thin, SplitOptions{}, 16, &reads), whole_image_split(thin, SplitOptions{})));
  EXPECT_EQ(reads, 1);
  std::vector<float> out(6 * 100 * 100);
  Status failed = frequency_split_rows(100, 100, [](int, int, float*) { return Status::error("photo.jpg: truncated"); },
                                       SplitOptions{}, out.data(), 8);
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.message(), "photo.jpg: truncated");
  SplitOptions bad;
  bad.sigma_g = -1.f;
  EXPECT_FALSE(frequency_split_rows(100, 100, [](int, int, float*) { return Status::ok(); }, bad, out.data()));
  EXPECT_FALSE(frequency_split_rows(0, 100, [](int, int, float*) { return Status::ok(); }, SplitOptions{}, out.data()));
}

// Rows read through the cache, in bands and in any order, are load_photos' pixels and alpha.
TEST(PhotoCache, ReadsExactlyWhatLoadPhotosReads) {
  const std::string dir = test::scratch_dir();
  Image rgb = edgy_photo(90, 70, 3u);
  Image rgba(90, 70, 4), grey(90, 70, 1);
  for (int y = 0; y < 70; ++y)
    for (int x = 0; x < 90; ++x) {
      for (int k = 0; k < 3; ++k) rgba.at(x, y, k) = rgb.at(x, y, k);
      rgba.at(x, y, 3) = x < 30 ? 0.f : (x < 40 ? 0.45f : 1.f);
      grey.at(x, y) = rgb.at(x, y, 1);
    }
  std::vector<Camera> cams;
  for (const char* name : {"rgb.png", "rgb.jpg", "rgba.png", "grey.png", "rgb.exr"}) {
    const std::string path = dir + "/" + name;
    const std::string n = name;
    ASSERT_TRUE(write_image_linear(path, n == "rgba.png" ? rgba : n == "grey.png" ? grey : rgb));
    Camera c = look_at_camera(n, 90, 70, 50.0, {0, -5, 1}, {0, 0, 1}, {0, 0, 1});
    c.image = path;
    cams.push_back(c);
  }
  std::vector<std::vector<uint8_t>> alpha;
  auto photos = load_photos(cams, &alpha);
  ASSERT_TRUE(photos) << photos.message();
  PhotoCache cache(16);
  for (size_t i = 0; i < cams.size(); ++i) {
    auto info = cache.info(cams[i].image);
    ASSERT_TRUE(info) << info.message();
    EXPECT_EQ(info->width, 90);
    EXPECT_EQ(info->height, 70);
    EXPECT_EQ(info->has_alpha, !alpha[i].empty()) << cams[i].name;
    std::vector<float> got(90 * 70 * 3, -1.f);
    std::vector<uint8_t> mask(90 * 70, 7);
    for (auto [y0, y1] : {std::pair{40, 70}, std::pair{0, 25}, std::pair{20, 45}})
      ASSERT_TRUE(cache.read_rows(cams[i].image, y0, y1, got.data() + size_t(y0) * 270, mask.data() + size_t(y0) * 90));
    EXPECT_EQ(std::memcmp(got.data(), (*photos)[i].pixels.data(), got.size() * sizeof(float)), 0) << cams[i].name;
    if (!alpha[i].empty()) {
      EXPECT_EQ(mask, alpha[i]) << cams[i].name;
    }
    cache.release(cams[i].image);
  }
  EXPECT_NE(alpha[2], std::vector<uint8_t>{});
  // Errors name the file.
  auto missing = cache.info(dir + "/none.png");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("none.png: no such file"), std::string::npos) << missing.message();
  { std::ofstream(dir + "/junk.png") << "not a png"; }
  auto junk = cache.info(dir + "/junk.png");
  ASSERT_FALSE(junk);
  EXPECT_NE(junk.message().find("junk.png: cannot read image"), std::string::npos) << junk.message();
}

// A plane photographed by five cameras with different exposures, one photo with an alpha
// channel, masks from a folder, a mix of PNG and JPEG files.
struct FileScene {
  std::string dir;
  Mesh proxy = test::textured_plane(-1.f, 4.f, 3.f);
  std::vector<Camera> cameras = test::plane_cameras(5, 200, 150);
  std::string masks;
  FileScene() {
    dir = test::scratch_dir();
    masks = dir + "/masks";
    fs::create_directories(masks);
    const glm::vec3 gains[5] = {{1.f, 1.f, 1.f}, {0.8f, 0.85f, 0.9f}, {1.2f, 1.1f, 1.15f}, {0.9f, 1.2f, 0.8f}, {1.1f, 0.9f, 1.f}};
    for (size_t i = 0; i < cameras.size(); ++i) {
      Camera& c = cameras[i];
      Image photo = test::photograph_plane(c, -1.f, 4.f, 3.f);
      for (size_t p = 0; p < photo.pixel_count(); ++p)
        for (int k = 0; k < 3; ++k) photo.pixels[p * 3 + size_t(k)] *= gains[i][k];
      c.image = dir + "/" + c.name + (i % 2 ? ".jpg" : ".png");
      if (i == 2) {  // transparent top-left corner
        Image rgba(c.width, c.height, 4);
        for (int y = 0; y < c.height; ++y)
          for (int x = 0; x < c.width; ++x) {
            for (int k = 0; k < 3; ++k) rgba.at(x, y, k) = photo.at(x, y, k);
            rgba.at(x, y, 3) = x < 60 && y < 50 ? 0.f : 1.f;
          }
        EXPECT_TRUE(write_image_linear(c.image, rgba));
      } else {
        EXPECT_TRUE(write_image_linear(c.image, photo));
      }
      Image mask(c.width, c.height, 1, 1.f);
      if (i == 1 || i == 2)  // a bar occluding the right side
        for (int y = 0; y < c.height; ++y)
          for (int x = c.width - 50; x < c.width - 20; ++x) mask.at(x, y) = 0.f;
      EXPECT_TRUE(write_image_linear(masks + "/" + c.name + ".png", mask));
    }
  }
  PipelineOptions options(bool exposure = true) const {
    PipelineOptions o;
    o.texel_size = 0.02f;
    o.equalize_exposure = exposure;
    return o;
  }
  // The all-in-memory bake, as `machtex bake` did it before photos were streamed.
  std::vector<uint8_t> in_memory(PipelineOptions o, bool folder_masks, PipelineReport* rep = nullptr) const {
    std::vector<std::vector<uint8_t>> alpha;
    auto photos = load_photos(cameras, &alpha);
    EXPECT_TRUE(photos) << photos.message();
    o.masks = std::move(alpha);
    if (folder_masks) {
      auto m = load_masks(cameras, masks);
      EXPECT_TRUE(m) << m.message();
      o.masks = intersect_masks(std::move(o.masks), *m);
    }
    auto asset = bake_proxy_in_memory(proxy, cameras, *photos, o, {}, rep);
    EXPECT_TRUE(asset) << asset.message();
    auto bytes = serialize_asset(*asset);
    EXPECT_TRUE(bytes);
    return *bytes;
  }
  std::vector<uint8_t> streamed(const PipelineOptions& o, bool folder_masks, PhotoFileOptions files,
                                PipelineReport* rep = nullptr) const {
    if (folder_masks) files.mask_folder = masks;
    auto asset = bake_proxy_from_files(proxy, cameras, files, o, {}, rep);
    EXPECT_TRUE(asset) << asset.message();
    if (!asset) return {};
    auto bytes = serialize_asset(*asset);
    EXPECT_TRUE(bytes);
    return *bytes;
  }
};

TEST(StreamedBake, GivesTheInMemoryBakesAssetByteForByte) {
  FileScene s;
  PhotoFileOptions banded;
  banded.band_rows = 24;  // 150-row photos in bands
  banded.keep_split_mb = 0;
  PhotoFileOptions kept;  // whole-image splits, every photo kept between the passes
  kept.keep_split_mb = 64;
  PhotoFileOptions some;  // two photos kept, the rest read twice
  some.band_rows = 40;
  some.keep_split_mb = 1;
  PipelineReport mem, str;
  const std::vector<uint8_t> reference = s.in_memory(s.options(), true, &mem);
  EXPECT_EQ(s.streamed(s.options(), true, banded, &str), reference);
  EXPECT_EQ(s.streamed(s.options(), true, kept), reference);
  EXPECT_EQ(s.streamed(s.options(), true, some), reference);
  // The gains were really estimated (different from 1) and masks really used.
  ASSERT_EQ(str.exposure_gains.size(), 5u);
  EXPECT_EQ(str.exposure_gains, mem.exposure_gains);
  EXPECT_EQ(str.exposure_texels, mem.exposure_texels);
  EXPECT_GT(std::abs(str.exposure_gains[1].x / str.exposure_gains[0].x - 0.8f), 0.f);
  EXPECT_NEAR(str.exposure_gains[1].x / str.exposure_gains[0].x, 0.8f, 0.05f);
  EXPECT_EQ(str.alpha_masks, 1u);
  EXPECT_EQ(str.stats.visible_samples, mem.stats.visible_samples);
  EXPECT_EQ(str.stats.rays, mem.stats.rays);
  // Without exposure equalisation, without folder masks, in half floats.
  EXPECT_EQ(s.streamed(s.options(false), true, banded), s.in_memory(s.options(false), true));
  EXPECT_EQ(s.streamed(s.options(), false, banded), s.in_memory(s.options(), false));
  PipelineOptions half = s.options();
  half.bake.encoding = SampleEncoding::half;
  EXPECT_EQ(s.streamed(half, true, banded), s.in_memory(half, true));
  // Alpha ignored: as load_photos without alpha masks.
  PhotoFileOptions no_alpha = banded;
  no_alpha.alpha_masks = false;
  auto photos = load_photos(s.cameras);
  ASSERT_TRUE(photos);
  PipelineOptions plain = s.options();
  auto reference_plain = bake_proxy_in_memory(s.proxy, s.cameras, *photos, plain, {}, nullptr);
  ASSERT_TRUE(reference_plain);
  EXPECT_EQ(s.streamed(plain, false, no_alpha), *serialize_asset(*reference_plain));
}

// The streamed bake on in-memory photos (the API, without files): a generated many-chart atlas
// with gutters and a seam map, cancelled through progress.
TEST(StreamedBake, EqualsBakeAssetOnAManyChartAtlasAndCancels) {
  FileScene s;
  auto photos = load_photos(s.cameras);
  ASSERT_TRUE(photos);
  auto split = split_photos(*photos, SplitOptions{});
  ASSERT_TRUE(split);
  Mesh box;  // a folded strip: three faces of a box in front of the plane's cameras
  box.positions = {{-1, 0, 0}, {1, 0, 0}, {1, 0, 2}, {-1, 0, 2}, {-1, 1, 0}, {-1, 1, 2}, {1, 1, 0}, {1, 1, 2}};
  box.indices = {0, 1, 2, 0, 2, 3, 4, 0, 3, 4, 3, 5, 1, 6, 7, 1, 7, 2};
  AtlasOptions ao;
  ao.texel_size = 0.03f;
  ao.uv = UvPolicy::generate;
  auto atlas = build_atlas(box, ao);
  ASSERT_TRUE(atlas) << atlas.message();
  ASSERT_FALSE(atlas->gutter.empty());
  auto rays = RayScene::build(box);
  ASSERT_TRUE(rays);
  BakeOptions o;
  auto reference = bake_atlas_in_memory(*atlas, *rays, s.cameras, *split, o);
  ASSERT_TRUE(reference) << reference.message();
  size_t calls = 0;
  auto source = [&](size_t c, SplitPhoto* p) {
    ++calls;
    *p = (*split)[c];
    return Status::ok();
  };
  auto streamed = bake_atlas_streamed(*atlas, *rays, s.cameras, source, o, false);
  ASSERT_TRUE(streamed) << streamed.message();
  EXPECT_EQ(calls, s.cameras.size());
  EXPECT_EQ(*serialize_asset(*streamed), *serialize_asset(*reference));
  // With exposure: twice per camera, and estimate_exposure's gains.
  calls = 0;
  StreamedBakeReport report;
  auto equalised = bake_atlas_streamed(*atlas, *rays, s.cameras, source, o, true, {}, nullptr, &report);
  ASSERT_TRUE(equalised);
  EXPECT_EQ(calls, 2 * s.cameras.size());
  auto gains = estimate_exposure(*atlas, *rays, s.cameras, *split, o);
  ASSERT_TRUE(gains);
  EXPECT_EQ(report.exposure.gains, gains->gains);
  std::vector<SplitPhoto> equal = *split;
  apply_exposure(gains->gains, &equal);
  EXPECT_EQ(*serialize_asset(*equalised), *serialize_asset(*bake_atlas_in_memory(*atlas, *rays, s.cameras, equal, o)));

  auto cancelled = bake_atlas_streamed(*atlas, *rays, s.cameras, source, o, true,
                                       [](const char* stage, float) { return std::string(stage) != "sampling"; });
  ASSERT_FALSE(cancelled);
  EXPECT_NE(cancelled.message().find("cancelled"), std::string::npos);
  auto failing = bake_atlas_streamed(*atlas, *rays, s.cameras,
                                     [](size_t c, SplitPhoto*) {
                                       return c == 3 ? Status::error("cam_3.jpg: cannot decode image") : Status::ok();
                                     },
                                     o, false);
  ASSERT_FALSE(failing);
  // Camera 0's empty photo is the wrong size before camera 3 is reached.
  EXPECT_NE(failing.message().find("wrong size"), std::string::npos) << failing.message();
}

TEST(StreamedBake, ErrorsNameThePhotoBeforeTheBakeStarts) {
  FileScene s;
  std::vector<Camera> cams = s.cameras;
  cams[3].image = s.dir + "/gone.jpg";
  auto r = bake_proxy_from_files(s.proxy, cams, {}, s.options(), {}, nullptr);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("gone.jpg: no such file (camera 'cam_3')"), std::string::npos) << r.message();
  cams = s.cameras;
  cams[1].width = 100;
  r = bake_proxy_from_files(s.proxy, cams, {}, s.options(), {}, nullptr);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("image is 200x150 but camera 'cam_1' says 100x150"), std::string::npos) << r.message();
  fs::remove(s.masks + "/cam_4.png");
  PhotoFileOptions files;
  files.mask_folder = s.masks;
  r = bake_proxy_from_files(s.proxy, s.cameras, files, s.options(), {}, nullptr);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("mask of camera 'cam_4'"), std::string::npos) << r.message();
}

// The free-space check: an upper bound on the asset's size, compared before any photo is read.
TEST(DiskCheck, FailsUpFrontWhenTheAssetWouldNotFit) {
  FileScene s;
  PipelineOptions o = s.options();
  o.disk.folder = s.dir;
  uint64_t asked = 0;
  size_t photos_read = 0;
  o.disk.free_space = [&](const std::string& folder) -> Result<uint64_t> {
    EXPECT_EQ(folder, s.dir);
    ++asked;
    return uint64_t(150000);
  };
  PipelineReport rep;
  PhotoFileOptions files;
  auto r = bake_proxy_from_files(s.proxy, s.cameras, files, o, [&](const char*, float) { return ++photos_read, true; }, &rep);
  ASSERT_FALSE(r);
  EXPECT_EQ(asked, 1u);
  EXPECT_EQ(photos_read, 0u) << "the check comes before the photos";
  EXPECT_NE(r.message().find("GB in " + s.dir + ", only 0.00015 GB free"), std::string::npos)
      << r.message();
  // Plenty of space: the estimate bounds the real file size from above, not by much here (no
  // occluder: only the masks remove samples).
  o.disk.free_space = [](const std::string&) -> Result<uint64_t> { return uint64_t(1) << 40; };
  auto ok = bake_proxy_from_files(s.proxy, s.cameras, files, o, {}, &rep);
  ASSERT_TRUE(ok) << ok.message();
  const size_t bytes = serialize_asset(*ok)->size();
  EXPECT_GE(rep.estimated_asset_bytes, bytes);
  EXPECT_LT(double(rep.estimated_asset_bytes), 1.3 * double(bytes));
  EXPECT_GT(rep.estimated_asset_bytes, 150000u) << "the first attempt must have been short of space";
  // Space to keep free counts too; the in-memory pipeline checks the same way.
  o.disk.keep_free_bytes = (uint64_t(1) << 40);
  auto photos = load_photos(s.cameras);
  ASSERT_TRUE(photos);
  auto kept = bake_proxy_in_memory(s.proxy, s.cameras, *photos, o, {}, nullptr);
  ASSERT_FALSE(kept);
  EXPECT_NE(kept.message().find("kept free"), std::string::npos) << kept.message();
  // The real file system's free space.
  o.disk.keep_free_bytes = 0;
  o.disk.free_space = {};
  EXPECT_TRUE(bake_proxy_from_files(s.proxy, s.cameras, files, o, {}, nullptr));
}

}  // namespace
}  // namespace machtex
