// The glTF export (runtime/io/gltf_export.h) and its PNG data images (runtime/io/png_data.h):
// PNG round trips byte for byte over every shape and filter-friendly or hostile data, the decoder
// rejects broken files with a message, and a GLB decoded by an independent reading of
// runtime/web/EXTENSION.md gives back every texel entry, position and sample of the asset.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

#include <nlohmann/json.hpp>

#include "runtime/io/gltf_export.h"
#include "runtime/io/png_data.h"
#include "runtime/parallel.h"
#include "runtime/relief.h"
#include "runtime/runtime_fixtures.h"
#include "runtime/seam_filter.h"

namespace machtex {
namespace {

using nlohmann::json;

PngData random_image(int w, int h, int channels, int depth, int kind, uint32_t seed) {
  PngData img{w, h, channels, depth, std::vector<uint8_t>(size_t(w) * h * channels * (depth / 8))};
  std::mt19937 rng(seed);
  for (size_t i = 0; i < img.bytes.size(); ++i) {
    switch (kind) {
      case 0: img.bytes[i] = uint8_t(rng()); break;                    // noise: filters cannot help
      case 1: img.bytes[i] = uint8_t((i / 7) & 0xff); break;            // ramps
      default: img.bytes[i] = uint8_t(i % 97 < 3 ? rng() : 0); break;   // sparse
    }
  }
  return img;
}

TEST(PngData, RoundTripsEveryShapeByteForByte) {
  uint32_t seed = 1;
  for (int channels : {1, 3, 4})
    for (int depth : {8, 16})
      for (int kind = 0; kind < 3; ++kind)
        for (auto [w, h] : {std::pair{1, 1}, std::pair{7, 3}, std::pair{64, 33}, std::pair{301, 5}}) {
          const PngData img = random_image(w, h, channels, depth, kind, seed++);
          for (int level : {0, 6}) {
            auto png = encode_png(img, level);
            ASSERT_TRUE(png) << png.message();
            auto back = decode_png(png->data(), png->size());
            ASSERT_TRUE(back) << back.message();
            EXPECT_EQ(back->width, w);
            EXPECT_EQ(back->height, h);
            EXPECT_EQ(back->channels, channels);
            EXPECT_EQ(back->bit_depth, depth);
            EXPECT_EQ(back->bytes, img.bytes) << channels << "ch " << depth << "bit kind " << kind << " " << w << "x" << h;
          }
        }
}

TEST(PngData, SixteenBitSamplesAreBigEndianInTheFile) {
  PngData img{1, 1, 1, 16, {0x34, 0x12}};  // native little-endian 0x1234
  auto png = encode_png(img, 0);
  ASSERT_TRUE(png);
  // Stored block of the zlib stream: ... filter byte 0, then the sample, high byte first.
  const std::vector<uint8_t> want = {0x00, 0x12, 0x34};
  EXPECT_NE(std::search(png->begin(), png->end(), want.begin(), want.end()), png->end());
}

TEST(PngData, SmoothDataCompresses) {
  PngData img{512, 256, 4, 8, std::vector<uint8_t>(512 * 256 * 4)};
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 512; ++x) {
      const float v = 0.01f * float(x) + 3.f;  // a row of increasing floats, the same every row
      std::memcpy(&img.bytes[(size_t(y) * 512 + x) * 4], &v, 4);
    }
  auto png = encode_png(img);
  ASSERT_TRUE(png);
  EXPECT_LT(png->size(), img.bytes.size() / 20);
}

TEST(PngData, BadInputIsAnErrorNotACrash) {
  EXPECT_FALSE(encode_png(PngData{0, 1, 1, 8, {}}));
  EXPECT_FALSE(encode_png(PngData{1, 1, 2, 8, {0, 0}}));
  EXPECT_FALSE(encode_png(PngData{1, 1, 1, 4, {0}}));
  EXPECT_FALSE(encode_png(PngData{2, 2, 1, 8, {0, 0, 0}}));  // wrong byte count
  const PngData img = random_image(16, 16, 4, 8, 1, 7);
  const std::vector<uint8_t> good = *encode_png(img);
  auto expect_error = [](std::vector<uint8_t> bytes, const char* needle) {
    auto r = decode_png(bytes.data(), bytes.size(), "x.png");
    ASSERT_FALSE(r) << needle;
    EXPECT_NE(r.message().find("x.png"), std::string::npos) << r.message();
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  expect_error({}, "signature");
  expect_error(std::vector<uint8_t>(good.begin(), good.begin() + 40), "");
  std::vector<uint8_t> flipped = good;
  flipped[40] ^= 0x55;  // inside IDAT: its CRC no longer matches
  expect_error(flipped, "CRC");
  std::vector<uint8_t> no_end(good.begin(), good.end() - 12);
  expect_error(no_end, "IEND");
  // Every truncation is a clean error.
  for (size_t n = 0; n < good.size(); n += 7) {
    auto r = decode_png(good.data(), n);
    EXPECT_FALSE(r) << n;
  }
}

// A header that claims more rows than its data could inflate to is refused before the rows are
// allocated: before the bound, a PNG of a few dozen bytes claiming 65535 x 65535 RGBA16 made the
// decoder allocate 34 GB (found while writing the png fuzz target).
TEST(PngData, AHeaderLargerThanItsDataCanHoldIsRefusedBeforeAllocating) {
  std::vector<uint8_t> png = *encode_png(random_image(4, 4, 4, 16, 1, 3));
  auto put_be = [&](size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) png[at + i] = uint8_t(v >> (24 - 8 * i));
  };
  put_be(16, 65535);  // IHDR's width and height (after the signature, the length and the type)
  put_be(20, 65535);
  put_be(29, crc32(png.data() + 12, 17));  // IHDR's CRC, over its type and body
  auto r = decode_png(png.data(), png.size(), "huge.png");
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("huge.png: image data of"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("is too short for a 65535 x 65535 image"), std::string::npos) << r.message();
}

// The asset of the runtime tests, with holes, a gutter and two encodings.
AssetData fixture_asset(SampleEncoding encoding) {
  test::PlaneAssetSpec spec;
  spec.width = 37;
  spec.height = 21;
  spec.encoding = encoding;
  spec.cameras = test::arc_cameras(5);
  spec.on_proxy = [](int i, int j) { return i < 34 && j < 19; };
  spec.sees = [](int i, int j, int c) { return (i + 2 * j + c) % 4 != 0 && !(i < 3 && j < 3); };
  spec.sample = [](int i, int j, int c) {
    test::SampleValue v;
    v.t_n = glm::vec3(0.1f + 0.02f * float(i % 9), 0.3f + 0.01f * float(j), 0.05f * float(c));
    v.t_m = glm::vec3(((i + c) % 3 == 0) ? 0.08f : -0.03f, 0.f, 0.02f);
    v.border = 0.2f + 0.15f * float(c);
    return v;
  };
  AssetData d = test::make_plane_asset(spec);
  // Gutter: the column right of the proxy repeats its left neighbour.
  for (uint32_t j = 0; j < 19; ++j)
    for (size_t r = 0; r < d.texels.size(); ++r)
      if (d.texels[r].texel == j * 37 + 33) d.gutter.push_back({j * 37 + 34, uint32_t(r)});
  return d;
}

struct Glb {
  json gltf;
  std::vector<uint8_t> bin;
};
Glb parse_glb(const std::vector<uint8_t>& bytes) {
  Glb g;
  uint32_t head[5];
  std::memcpy(head, bytes.data(), 20);
  EXPECT_EQ(head[0], 0x46546C67u);
  EXPECT_EQ(head[1], 2u);
  EXPECT_EQ(head[2], bytes.size());
  EXPECT_EQ(head[4], 0x4E4F534Au);
  g.gltf = json::parse(bytes.begin() + 20, bytes.begin() + 20 + head[3]);
  const size_t at = 20 + head[3];
  uint32_t bin_head[2];
  std::memcpy(bin_head, bytes.data() + at, 8);
  EXPECT_EQ(bin_head[1], 0x004E4942u);
  g.bin.assign(bytes.begin() + long(at) + 8, bytes.begin() + long(at) + 8 + bin_head[0]);
  return g;
}
PngData image(const Glb& g, int index) {
  const json& view = g.gltf["bufferViews"][g.gltf["images"][index]["bufferView"].get<int>()];
  auto png = decode_png(g.bin.data() + view["byteOffset"].get<size_t>(), view["byteLength"].get<size_t>());
  EXPECT_TRUE(png) << png.message();
  return png ? *png : PngData{};
}

class GltfExport : public ::testing::TestWithParam<SampleEncoding> {};

TEST_P(GltfExport, TheExtensionGivesBackEveryTexelAndSample) {
  const AssetData data = fixture_asset(GetParam());
  const Asset asset = Asset::from_data(data);
  GltfExportOptions o;
  o.rows_per_page = 1;  // 2048 samples per page: several pages
  GltfExportReport rep;
  auto bytes = export_gltf(asset.view(), o, &rep);
  ASSERT_TRUE(bytes) << bytes.message();
  EXPECT_EQ(rep.glb_bytes, bytes->size());
  const Glb g = parse_glb(*bytes);
  const json& ext = g.gltf["extensions"]["MACHTEX_view_dependent"];
  EXPECT_EQ(ext["version"], 1);
  EXPECT_EQ(g.gltf["extensionsUsed"].size(), 2u);
  EXPECT_FALSE(g.gltf.contains("extensionsRequired"));
  EXPECT_EQ(ext["atlas"]["width"], 37);
  EXPECT_EQ(ext["atlas"]["height"], 21);
  EXPECT_EQ(ext["sampleCount"], data.sample_count());
  EXPECT_EQ(ext["texelCount"], data.texels.size());
  ASSERT_EQ(ext["cameras"].size(), data.cameras.size());
  for (size_t c = 0; c < data.cameras.size(); ++c) {
    const json& jc = ext["cameras"][c];
    EXPECT_EQ(jc["name"], data.cameras[c].name);
    const glm::dvec3 centre = data.cameras[c].center();
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(jc["center"][i].get<double>(), centre[i], 1e-12);
    // R row-major: x_c = R X + t reproduces the camera's transform.
    const glm::dvec3 x(0.3, -0.7, 0.2), want = data.cameras[c].to_camera(x);
    for (int r = 0; r < 3; ++r) {
      double v = jc["t"][r].get<double>();
      for (int k = 0; k < 3; ++k) v += jc["R"][3 * r + k].get<double>() * x[k];
      EXPECT_NEAR(v, want[r], 1e-12);
    }
  }

  // The texel table and the positions.
  const PngData table = image(g, ext["images"]["texels"].get<int>());
  const PngData pos = image(g, ext["images"]["positions"].get<int>());
  ASSERT_EQ(table.width, 37);
  ASSERT_EQ(table.height, 21);
  ASSERT_EQ(table.channels, 4);
  ASSERT_EQ(table.bit_depth, 16);
  ASSERT_EQ(pos.height, 3 * 21);
  const uint16_t* t = reinterpret_cast<const uint16_t*>(table.bytes.data());
  const float* p = reinterpret_cast<const float*>(pos.bytes.data());
  std::vector<int> kind(37 * 21, 0);
  for (size_t r = 0; r < data.texels.size(); ++r) {
    const TexelRecord& rec = data.texels[r];
    const uint16_t* e = t + 4 * rec.texel;
    const uint64_t first = data.sample_offsets[r], count = data.sample_offsets[r + 1] - first;
    EXPECT_EQ(e[0], count ? 1 : 2);
    if (count) {
      EXPECT_EQ(e[1] | (uint64_t(e[2]) << 16), first);
      EXPECT_EQ(e[3], count);
    }
    for (int c = 0; c < 3; ++c) EXPECT_EQ(p[size_t(c) * 37 * 21 + rec.texel], rec.position[c]);
    kind[rec.texel] = e[0];
  }
  for (const GutterRecord& gr : data.gutter) {
    const uint16_t* e = t + 4 * gr.texel;
    EXPECT_EQ(e[0], 3);
    EXPECT_EQ(e[1] | (uint32_t(e[2]) << 16), data.texels[gr.source].texel);
    kind[gr.texel] = 3;
  }
  size_t holes = 0;
  for (int i = 0; i < 37 * 21; ++i) {
    if (kind[i] == 0) {
      EXPECT_EQ(t[4 * i], 0) << i;
    }
    holes += kind[i] == 2;
  }
  EXPECT_GT(holes, 0u);

  // The samples, page by page.
  const json& cams = ext["images"]["sampleCameras"];
  ASSERT_EQ(cams.size(), (data.sample_count() + 2047) / 2048);
  ASSERT_GE(cams.size(), 2u);
  for (size_t page = 0; page < cams.size(); ++page) {
    const PngData cam = image(g, cams[page].get<int>());
    const PngData tn = image(g, ext["images"]["sampleTn"][page].get<int>());
    const PngData tm = image(g, ext["images"]["sampleTm"][page].get<int>());
    ASSERT_EQ(cam.width, 2048);
    ASSERT_EQ(cam.channels, 1);
    ASSERT_EQ(tn.channels, 4);
    ASSERT_EQ(tm.channels, 3);
    const uint16_t* cv = reinterpret_cast<const uint16_t*>(cam.bytes.data());
    for (size_t k = 0; k < 2048; ++k) {
      const size_t i = page * 2048 + k;
      if (i >= data.sample_count()) {
        EXPECT_EQ(cv[k], 0);
        continue;
      }
      if (GetParam() == SampleEncoding::srgb8) {
        const Sample8& s = data.samples8[i];
        EXPECT_EQ(cv[k], s.camera);
        EXPECT_EQ(tn.bytes[4 * k], s.t_n[0]);
        EXPECT_EQ(tn.bytes[4 * k + 2], s.t_n[2]);
        EXPECT_EQ(tn.bytes[4 * k + 3], s.weight);
        EXPECT_EQ(int8_t(tm.bytes[3 * k]), s.t_m[0]);
        EXPECT_EQ(int8_t(tm.bytes[3 * k + 2]), s.t_m[2]);
      } else {
        const SampleHalf& s = data.samples_half[i];
        const uint16_t* a = reinterpret_cast<const uint16_t*>(tn.bytes.data());
        const uint16_t* b = reinterpret_cast<const uint16_t*>(tm.bytes.data());
        EXPECT_EQ(cv[k], s.camera);
        EXPECT_EQ(a[4 * k + 1], s.t_n[1]);
        EXPECT_EQ(a[4 * k + 3], s.weight);
        EXPECT_EQ(b[3 * k + 2], s.t_m[2]);
      }
    }
  }
  // The mesh accessors and the fallback.
  EXPECT_EQ(g.gltf["accessors"][0]["count"], data.positions.size());
  EXPECT_EQ(g.gltf["accessors"][2]["count"], data.indices.size());
  const PngData fallback = image(g, 0);
  EXPECT_EQ(fallback.width, 37);
  EXPECT_EQ(fallback.channels, 3);
}

TEST_P(GltfExport, IsDeterministicForAnyThreadCount) {
  const Asset asset = Asset::from_data(fixture_asset(GetParam()));
  set_runtime_threads(1);
  auto a = export_gltf(asset.view());
  set_runtime_threads(0);
  auto b = export_gltf(asset.view());
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
}

INSTANTIATE_TEST_SUITE_P(Encodings, GltfExport, ::testing::Values(SampleEncoding::srgb8, SampleEncoding::half),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(GltfExportScene, UpIsUpAndTheFallbackShowsTheBlend) {
  const Asset asset = Asset::from_data(fixture_asset(SampleEncoding::srgb8));
  GltfExportReport rep;
  auto bytes = export_gltf(asset.view(), {}, &rep);
  ASSERT_TRUE(bytes);
  const Glb g = parse_glb(*bytes);
  // The fixture's cameras look slightly down at a +z-up world: their mean up snaps to +z, and
  // the node turns +z into glTF's +Y.
  const json& m = g.gltf["nodes"][0]["matrix"];
  const glm::dvec3 z_image(m[8].get<double>(), m[9].get<double>(), m[10].get<double>());  // column 2
  EXPECT_NEAR(z_image.y, 1.0, 1e-9);
  EXPECT_NEAR(glm::length(z_image), 1.0, 1e-9);
  // The fallback texture is the blend from the cameras' mean centre, holes filled.
  glm::dvec3 mean(0.0);
  for (const Camera& c : asset.view().cameras) mean += c.center() / double(asset.view().cameras.size());
  EXPECT_NEAR(rep.fallback_viewer.y, float(mean.y), 1e-5);
  ViewTexture tex;
  blend_view(asset.view(), rep.fallback_viewer, BlendOptions{}, &tex);
  const PngData fallback = image(g, 0);
  size_t compared = 0;
  for (size_t i = 0; i < tex.state.size(); ++i) {
    if (tex.state[i] != ViewTexture::kSeen) continue;
    for (int c = 0; c < 3; ++c) EXPECT_EQ(fallback.bytes[3 * i + c], linear_to_srgb8(tex.rgb[3 * i + c])) << i;
    ++compared;
  }
  EXPECT_GT(compared, 100u);
  EXPECT_GT(rep.fallback_holes_filled, 0u);
}

}  // namespace
}  // namespace machtex

namespace machtex {
namespace {

// The fixture with heights (a raised block, a ramp) for the relief export.
AssetData relief_fixture() {
  AssetData d = fixture_asset(SampleEncoding::srgb8);
  for (const TexelRecord& t : d.texels) {
    const int i = int(t.texel % 37u), j = int(t.texel / 37u);
    d.heights.push_back(i >= 10 && i < 20 && j >= 5 && j < 12 ? 0.1f : 0.004f * float(j));
  }
  d.relief_range = 0.2f;
  return d;
}

// The relief member and its field image give back the heights and exactly what ReliefField
// marches with (normals, texel-space frames, charts), 0 off the proxy; the page bounds and the
// march's parameters are the asset's and ReliefOptions' defaults.
TEST(GltfExportRelief, TheFieldGivesBackWhatTheMarchReads) {
  const Asset asset = Asset::from_data(relief_fixture());
  const AssetView& v = asset.view();
  ASSERT_TRUE(v.has_relief());
  auto bytes = export_gltf(v);
  ASSERT_TRUE(bytes) << bytes.message();
  const Glb g = parse_glb(*bytes);
  const json& relief = g.gltf["extensions"][kGltfExtensionName]["relief"];
  ASSERT_TRUE(relief.is_object());
  const int field_index = relief["field"].get<int>();
  EXPECT_EQ(field_index, int(g.gltf["images"].size()) - 1);
  EXPECT_EQ(g.gltf["images"][field_index]["name"], "reliefField");
  ASSERT_EQ(relief["pages"].size(), size_t(v.pages));
  EXPECT_EQ(relief["pages"][0][0].get<float>(), v.relief_pages[0].h_min);
  EXPECT_EQ(relief["pages"][0][1].get<float>(), v.relief_pages[0].h_max);
  EXPECT_EQ(relief["range"].get<float>(), 0.2f);
  const ReliefOptions defaults;
  EXPECT_EQ(relief["march"]["maxSteps"].get<int>(), defaults.max_steps);
  EXPECT_EQ(relief["march"]["refineSteps"].get<int>(), defaults.refine_steps);
  EXPECT_EQ(relief["march"]["minCos"].get<float>(), defaults.min_cos);
  EXPECT_FALSE(relief["crossesSeams"].get<bool>());

  const PngData field = image(g, field_index);
  const size_t w = v.atlas_width, h = v.atlas_height, plane = w * h;
  ASSERT_EQ(field.width, int(w));
  ASSERT_EQ(field.height, int(11 * h));
  ASSERT_EQ(field.channels, 4);
  ASSERT_EQ(field.bit_depth, 8);
  auto at = [&](int k, size_t i) {
    float f;
    std::memcpy(&f, field.bytes.data() + 4 * (size_t(k) * plane + i), 4);
    return f;
  };
  const ReliefField march(v);
  std::vector<uint8_t> on(plane, 0);
  size_t framed = 0;
  for (size_t r = 0; r < v.texels.size; ++r) {
    const size_t i = v.texels[r].texel;
    on[i] = 1;
    EXPECT_EQ(at(0, i), v.heights[r]);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(at(1 + c, i), march.normal(r)[c]);
      EXPECT_EQ(at(4 + c, i), march.grad_x(r)[c]);
      EXPECT_EQ(at(7 + c, i), march.grad_y(r)[c]);
    }
    uint32_t chart;
    std::memcpy(&chart, field.bytes.data() + 4 * (10 * plane + i), 4);
    EXPECT_EQ(chart, march.chart(r));
    framed += march.grad_x(r) != glm::vec3(0.f);
  }
  EXPECT_GT(framed, v.texels.size / 2);
  for (size_t i = 0; i < plane; ++i) {
    if (on[i]) continue;
    for (int k = 0; k < 11; ++k) ASSERT_EQ(at(k, i), 0.f) << "texel " << i << " plane " << k;
  }
}

// With texel charts and a seam map the relief member lists the crossings the march probes
// through: per crossing where SeamNeighbourhood::locate finds a texel, in the asset's order, its
// x, y, chart and that texel; a crossing that leads nowhere is left out. The march's parameters
// are one tile level of 8 texels and the fade's.
TEST(GltfExportRelief, TheCrossingsAreTheTexelsTheMarchProbes) {
  AssetData d = relief_fixture();
  constexpr int kSplit = 17, kRadius = 3;
  for (const TexelRecord& t : d.texels) d.texel_charts.push_back(int(t.texel % 37u) < kSplit ? 0 : 1);
  for (uint32_t chart = 0; chart < 2; ++chart)
    for (int y = -1; y < 19; ++y)  // row -1: above the atlas, to rows off the proxy (nowhere)
      for (int g = 0; g < kRadius; ++g) {
        SeamCrossing c{};
        c.x = chart == 0 ? kSplit + g : kSplit - kRadius + g;
        c.y = y;
        c.chart = chart;
        c.target_chart = 1 - chart;
        c.target[0] = float(c.x) + 0.5f + 0.3f * float(g % 2);  // off the texel centre: locate picks
        c.target[1] = y < 0 ? 20.5f : float(y) + 0.5f;          // the largest bilinear weight
        c.rotation[0] = 1.f;
        d.seam_crossings.push_back(c);
      }
  std::sort(d.seam_crossings.begin(), d.seam_crossings.end(), seam_crossing_less);
  d.seam_radius = float(kRadius);
  const Asset asset = Asset::from_data(std::move(d));
  const AssetView& v = asset.view();
  auto bytes = export_gltf(v);
  ASSERT_TRUE(bytes) << bytes.message();
  const Glb g = parse_glb(*bytes);
  const json& relief = g.gltf["extensions"][kGltfExtensionName]["relief"];
  EXPECT_TRUE(relief["crossesSeams"].get<bool>());
  const ReliefOptions defaults;
  EXPECT_EQ(relief["march"]["tileSizes"], json::array({8}));
  EXPECT_EQ(relief["march"]["fadeStart"].get<float>(), defaults.fade_start);
  EXPECT_EQ(relief["march"]["fadeEnd"].get<float>(), defaults.fade_end);
  ASSERT_TRUE(relief.contains("crossings"));
  const int index = relief["crossings"]["image"].get<int>();
  EXPECT_EQ(index, int(g.gltf["images"].size()) - 1);
  EXPECT_EQ(relief["field"].get<int>(), index - 1);
  EXPECT_EQ(g.gltf["images"][index]["name"], "reliefCrossings");
  const PngData img = image(g, index);
  const SeamNeighbourhood seams(v);
  std::vector<uint32_t> expected;
  for (const SeamCrossing& c : v.seam_crossings) {
    uint32_t texel;
    if (seams.locate(c.chart, c.x, c.y, &texel)) expected.insert(expected.end(), {uint32_t(c.x), uint32_t(c.y), c.chart, texel});
  }
  ASSERT_GT(expected.size(), 0u);
  EXPECT_LT(expected.size(), 4 * v.seam_crossings.size) << "the crossings above the atlas lead nowhere";
  EXPECT_EQ(relief["crossings"]["count"].get<size_t>(), expected.size() / 4);
  ASSERT_EQ(img.width, 4);
  ASSERT_EQ(img.height, int(expected.size() / 4));
  ASSERT_EQ(img.channels, 4);
  ASSERT_EQ(img.bit_depth, 8);
  std::vector<uint32_t> got(expected.size());
  std::memcpy(got.data(), img.bytes.data(), got.size() * 4);
  EXPECT_EQ(got, expected);
}

// Without heights the export is the relief export minus exactly what relief adds (its member, its
// image and that image's bytes at the end of the binary chunk): nothing else moves, so assets
// without heights export as they did before relief.
TEST(GltfExportRelief, WithoutHeightsNothingElseChanges) {
  AssetData plain_data = relief_fixture();
  plain_data.heights.clear();
  plain_data.relief_range = 0.f;
  const Asset with = Asset::from_data(relief_fixture()), without = Asset::from_data(std::move(plain_data));
  ASSERT_FALSE(without.view().has_relief());
  auto a = export_gltf(with.view());
  auto b = export_gltf(without.view());
  ASSERT_TRUE(a && b);
  Glb ga = parse_glb(*a);
  const Glb gb = parse_glb(*b);
  EXPECT_FALSE(gb.gltf["extensions"][kGltfExtensionName].contains("relief"));
  const int field = ga.gltf["extensions"][kGltfExtensionName]["relief"]["field"].get<int>();
  const int view = ga.gltf["images"][field]["bufferView"].get<int>();
  ASSERT_EQ(view, int(ga.gltf["bufferViews"].size()) - 1);
  const size_t offset = ga.gltf["bufferViews"][view]["byteOffset"].get<size_t>();
  ga.gltf["extensions"][kGltfExtensionName].erase("relief");
  ga.gltf["images"].erase(size_t(field));
  ga.gltf["bufferViews"].erase(size_t(view));
  ga.gltf["buffers"][0]["byteLength"] = offset;
  EXPECT_EQ(ga.gltf.dump(), gb.gltf.dump());
  ASSERT_LE(offset, ga.bin.size());
  EXPECT_TRUE(std::equal(gb.bin.begin(), gb.bin.end(), ga.bin.begin(), ga.bin.begin() + long(offset)) &&
              gb.bin.size() == offset);
}

// A volume asset (EXTENSION.md "Volume assets"): the 24 x 24 plane as voxels, a block of it unseen.
AssetData volume_fixture() {
  test::PlaneAssetSpec spec;
  spec.width = spec.height = 24;
  spec.cameras = test::arc_cameras(4);
  spec.sees = [](int i, int j, int c) { return !(i >= 10 && i < 14 && j >= 10 && j < 13) && (i + j + c) % 3 != 0; };
  spec.sample = [](int i, int j, int c) {
    test::SampleValue v;
    v.t_n = glm::vec3(0.1f + 0.03f * float(i % 7), 0.2f + 0.02f * float(j % 5), 0.1f + 0.1f * float(c));
    return v;
  };
  return test::volume_of_plane(test::make_plane_asset(spec));
}

TEST(GltfExportVolume, TheBricksTheRecordLayoutAndTheVertexColours) {
  const Asset asset = Asset::from_data(volume_fixture());
  const AssetView& a = asset.view();
  ASSERT_TRUE(a.is_volume());
  // Drawn on a mesh of its own: a triangle on three voxel centres (a seen one, one of the unseen
  // block, which the fallback's hole fill colours) and a point far off the band.
  const glm::vec3 far_off(5.f, 5.f, 5.f);
  const size_t seen = 30, hole = [&] {
    for (size_t r = 0; r < a.texels.size; ++r)
      if (a.sample_offsets[r + 1] == a.sample_offsets[r]) return r;
    return size_t(0);
  }();
  ASSERT_GT(a.sample_offsets[seen + 1], a.sample_offsets[seen]);
  ASSERT_EQ(a.sample_offsets[hole + 1], a.sample_offsets[hole]);
  auto centre = [&](size_t r) { return glm::vec3(a.texels[r].position[0], a.texels[r].position[1], a.texels[r].position[2]); };
  const std::vector<glm::vec3> positions = {centre(seen), centre(hole), far_off};
  const std::vector<uint32_t> indices = {0, 1, 2};
  GltfExportOptions o;
  o.mesh = {{positions.data(), positions.size()}, {}, {indices.data(), indices.size()}};
  o.volume_reach = 1.5f;
  auto bytes = export_gltf(a, o);
  ASSERT_TRUE(bytes) << bytes.message();
  const Glb g = parse_glb(*bytes);
  const json& ext = g.gltf["extensions"][kGltfExtensionName];
  EXPECT_EQ(ext["atlas"]["width"], kVolumeRowTexels);
  EXPECT_EQ(ext["atlas"]["height"], a.atlas_height);
  EXPECT_EQ(ext["atlas"]["pages"], 1);
  EXPECT_EQ(ext["fallback"]["image"], 0);
  EXPECT_FALSE(ext.contains("relief"));
  const json& vol = ext["volume"];
  for (int c = 0; c < 3; ++c) EXPECT_EQ(vol["origin"][c].get<float>(), a.voxel_grid.origin[c]);
  EXPECT_EQ(vol["voxelSize"].get<float>(), a.voxel_grid.voxel_size);
  EXPECT_EQ(vol["reach"].get<float>(), 1.5f);
  ASSERT_EQ(vol["brickCount"].get<size_t>(), a.voxel_bricks.size);
  // The brick table: the VOXB bytes, one brick per row.
  const PngData bricks = image(g, vol["bricks"].get<int>());
  EXPECT_EQ(g.gltf["images"][vol["bricks"].get<int>()]["name"], "voxelBricks");
  ASSERT_EQ(bricks.width, 20);
  ASSERT_EQ(size_t(bricks.height), a.voxel_bricks.size);
  ASSERT_EQ(bricks.channels * bricks.bit_depth, 32);
  EXPECT_EQ(std::memcmp(bricks.bytes.data(), a.voxel_bricks.data, bricks.bytes.size()), 0);
  // The mesh: positions and vertex colours, no uvs; the material has no texture.
  const json& prim = g.gltf["meshes"][0]["primitives"][0];
  EXPECT_FALSE(prim["attributes"].contains("TEXCOORD_0"));
  ASSERT_TRUE(prim["attributes"].contains("COLOR_0"));
  EXPECT_FALSE(g.gltf["materials"][0]["pbrMetallicRoughness"].contains("baseColorTexture"));
  EXPECT_FALSE(g.gltf.contains("textures"));
  const json& acc = g.gltf["accessors"][prim["attributes"]["COLOR_0"].get<int>()];
  EXPECT_EQ(acc["type"], "VEC3");
  ASSERT_EQ(acc["count"], 3);
  const json& view = g.gltf["bufferViews"][acc["bufferView"].get<int>()];
  glm::vec3 colour[3];
  std::memcpy(colour, g.bin.data() + view["byteOffset"].get<size_t>(), sizeof colour);
  // At a voxel's centre the lookup is that voxel's fallback colour: the fallback image's texel
  // (its record), within its sRGB rounding; beyond the reach, mid grey.
  const PngData fallback = image(g, 0);
  ASSERT_EQ(fallback.width, int(kVolumeRowTexels));
  for (int v = 0; v < 2; ++v) {
    const size_t r = v == 0 ? seen : hole;
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(linear_to_srgb(colour[v][c]), fallback.bytes[3 * r + size_t(c)] / 255.0, 0.51 / 255.0) << v << " " << c;
  }
  EXPECT_EQ(colour[2], glm::vec3(0.2f));
  // The texel table: every record seen (1) or a hole (2), none a gutter.
  const PngData table = image(g, ext["images"]["texels"].get<int>());
  const uint16_t* t = reinterpret_cast<const uint16_t*>(table.bytes.data());
  for (size_t r = 0; r < a.texels.size; ++r) EXPECT_EQ(t[4 * r], a.sample_offsets[r + 1] == a.sample_offsets[r] ? 2 : 1);

  // Without a mesh of its own the asset's mesh is drawn; an atlas asset takes no mesh of one's own.
  auto own = export_gltf(a);
  ASSERT_TRUE(own) << own.message();
  EXPECT_EQ(parse_glb(*own).gltf["accessors"][0]["count"], a.positions.size);
  const Asset atlas = Asset::from_data(fixture_asset(SampleEncoding::srgb8));
  auto refused = export_gltf(atlas.view(), o);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("--mesh plays volume assets only"), std::string::npos) << refused.message();
  const std::vector<uint32_t> bad_indices = {0, 1, 3};  // names a fourth vertex of three
  o.mesh = {{positions.data(), positions.size()}, {}, {bad_indices.data(), bad_indices.size()}};
  refused = export_gltf(a, o);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("names vertex 3 of 3"), std::string::npos) << refused.message();
  o.mesh = {};
  o.volume_reach = -1.f;
  refused = export_gltf(a, o);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find("reach"), std::string::npos) << refused.message();
}

}  // namespace
}  // namespace machtex
