// The relief chunks (HGHT, HPAG) and the texture-space parallax march (runtime/relief.h): the
// format round-trips and refuses every corrupt relief with one clear message; assets without
// heights write no relief chunk; the march finds the analytic crossing of a raised plane and a
// step, is independent of the thread count, and plays through every blend mode.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "runtime/asset.h"
#include "runtime/blend.h"
#include "runtime/detail/relief_kernel.h"
#include "runtime/parallel.h"
#include "runtime/playback.h"
#include "runtime/relief.h"
#include "runtime_fixtures.h"

namespace machtex {
namespace {

using test::edit_chunk;
using test::make_plane_asset;
using test::PlaneAssetSpec;

// The march's geometry without the fade toward the proxy (the full heights from every viewer).
ReliefOptions no_fade() {
  ReliefOptions o;
  o.fade_end = 0.f;
  return o;
}

AssetData relief_plane(int size, const std::function<float(int, int)>& height, float range = 0.5f) {
  PlaneAssetSpec spec;
  spec.width = spec.height = size;
  spec.sample = test::random_samples(7);
  AssetData d = make_plane_asset(spec);
  for (const TexelRecord& t : d.texels) d.heights.push_back(height(int(t.texel % uint32_t(size)), int(t.texel / uint32_t(size))));
  d.relief_range = range;
  return d;
}

TEST(ReliefAsset, RoundTripsHeightsAndPageBounds) {
  AssetData d = relief_plane(16, [](int i, int) { return i < 8 ? 0.1f : -0.05f; });
  auto bytes = serialize_asset(d);
  ASSERT_TRUE(bytes) << bytes.message();
  auto a = Asset::parse(*bytes, "relief.mtex");
  ASSERT_TRUE(a) << a.message();
  const AssetView& v = a->view();
  ASSERT_TRUE(v.has_relief());
  ASSERT_EQ(v.heights.size, d.texels.size());
  for (size_t k = 0; k < d.heights.size(); ++k) EXPECT_EQ(v.heights[k], d.heights[k]);
  ASSERT_EQ(v.relief_pages.size, 1u);
  EXPECT_EQ(v.relief_pages[0].h_min, -0.05f);
  EXPECT_EQ(v.relief_pages[0].h_max, 0.1f);
  EXPECT_EQ(v.relief_pages[0].range, 0.5f);
}

TEST(ReliefAsset, WithoutHeightsNoReliefChunkIsWritten) {
  AssetData d = relief_plane(8, [](int, int) { return 0.f; });
  d.heights.clear();
  auto bytes = serialize_asset(d);
  ASSERT_TRUE(bytes);
  const std::string text(bytes->begin(), bytes->end());
  EXPECT_EQ(text.find("HGHT"), std::string::npos);
  EXPECT_EQ(text.find("HPAG"), std::string::npos);
  auto a = Asset::parse(*bytes);
  ASSERT_TRUE(a);
  EXPECT_FALSE(a->view().has_relief());
}

TEST(ReliefAsset, CorruptReliefIsRefusedWithOneClearMessage) {
  AssetData d = relief_plane(8, [](int i, int) { return 0.01f * float(i); });
  auto good = serialize_asset(d);
  ASSERT_TRUE(good);
  struct Case {
    const char* name;
    std::vector<uint8_t> bytes;
    const char* needle;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Case> cases = {
      {"nan height", edit_chunk(*good, "HGHT", [&](uint8_t* p, size_t, uint64_t*) { std::memcpy(p + 8, &nan, 4); }),
       "height 2 is not a finite number"},
      {"height beyond the range",
       edit_chunk(*good, "HGHT", [&](uint8_t* p, size_t, uint64_t*) { const float h = 3.f; std::memcpy(p, &h, 4); }),
       "within the range"},
      {"wrong count", edit_chunk(*good, "HGHT", [&](uint8_t*, size_t, uint64_t* c) { *c -= 1; }), "heights for 64 texel records"},
      {"bounds disagree",
       edit_chunk(*good, "HPAG", [&](uint8_t* p, size_t, uint64_t*) { const float h = 0.3f; std::memcpy(p + 4, &h, 4); }),
       "disagree with its heights"},
      {"range not positive",
       edit_chunk(*good, "HPAG", [&](uint8_t* p, size_t, uint64_t*) { const float r = -1.f; std::memcpy(p + 8, &r, 4); }),
       "range must be a positive"},
      {"hght alone", edit_chunk(*good, "HPAG", [&](uint8_t*, size_t, uint64_t*) {}), nullptr},
  };
  // HPAG renamed: HGHT without its bounds.
  {
    std::vector<uint8_t> b = *good;
    uint32_t n;
    std::memcpy(&n, b.data() + 32, 4);
    for (uint32_t i = 0; i < n; ++i)
      if (std::memcmp(b.data() + 64 + 32 * i, "HPAG", 4) == 0) std::memcpy(b.data() + 64 + 32 * i, "XPAG", 4);
    cases.back().bytes = edit_chunk(b, "XPAG", [](uint8_t*, size_t, uint64_t*) {});
    cases.back().needle = "HGHT and HPAG chunks come together";
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    auto a = Asset::parse(c.bytes, "relief.mtex");
    ASSERT_FALSE(a);
    EXPECT_NE(a.message().find("relief.mtex: "), std::string::npos) << a.message();
    EXPECT_NE(a.message().find(c.needle), std::string::npos) << a.message();
    EXPECT_EQ(a.message().find('\n'), std::string::npos);
  }
  // The writer refuses the same mistakes before writing.
  AssetData bad = d;
  bad.heights[3] = nan;
  EXPECT_FALSE(serialize_asset(bad));
  bad = d;
  bad.heights.pop_back();
  EXPECT_FALSE(serialize_asset(bad));
  bad = d;
  bad.relief_range = 0.f;
  EXPECT_FALSE(serialize_asset(bad));
}

// The record the analytic crossing lands on: a viewer ray through record r's proxy point meets the
// plane at height h (constant) at p + (h / dn) d.
TEST(ReliefMarch, ConstantHeightShiftsByTheAnalyticParallax) {
  const int size = 64;
  const float h = 0.1f;  // 3.2 texels of 1/32 m
  AssetData d = relief_plane(size, [&](int, int) { return h; });
  Asset a = Asset::from_data(d);
  const AssetView& v = a.view();
  ReliefField field(v);
  ASSERT_TRUE(field.has_relief());
  const glm::vec3 viewer(-2.f, -2.f, 0.3f);
  ReliefRemap remap;
  march_relief(field, viewer, no_fade(), &remap);
  ASSERT_EQ(remap.source.size(), v.texels.size);
  size_t checked = 0, exact = 0;
  for (size_t r = 0; r < v.texels.size; ++r) {
    const TexelRecord& t = v.texels[r];
    const int i = int(t.texel % size), j = int(t.texel / size);
    if (i < 12 || j < 12 || i >= size - 12 || j >= size - 12) continue;
    const glm::vec3 p(t.position[0], t.position[1], t.position[2]);
    const glm::vec3 dir = glm::normalize(p - viewer);
    const glm::vec3 q = p + (h / glm::dot(dir, glm::vec3(0, -1, 0))) * dir;
    const int ei = int(std::floor((q.x + 1.f) * size / 2.f)), ej = int(std::floor((1.f - q.z) * size / 2.f));
    const TexelRecord& s = v.texels[remap.source[r]];
    const int si = int(s.texel % size), sj = int(s.texel / size);
    EXPECT_LE(std::abs(si - ei), 1) << i << "," << j;
    EXPECT_LE(std::abs(sj - ej), 1) << i << "," << j;
    exact += si == ei && sj == ej;
    ++checked;
    // Weights are computed at the displaced point of the source record.
    EXPECT_NEAR(remap.position[r].y, -h, 1e-6f);
  }
  EXPECT_GT(checked, 1000u);
  EXPECT_GT(double(exact), 0.8 * double(checked));
  EXPECT_GT(remap.moved, checked / 2);
}

TEST(ReliefMarch, AStepHidesWhatIsBehindIt) {
  // A block 0.2 m proud for i >= 32, seen from the +x side: rays towards the low texels next to
  // the step (i < 32) hit the block first.
  const int size = 64;
  AssetData d = relief_plane(size, [](int i, int) { return i >= 32 ? 0.2f : 0.f; });
  Asset a = Asset::from_data(d);
  ReliefField field(a.view());
  const glm::vec3 viewer(3.f, -2.f, 0.f);  // to the +x side, 56 degrees off the normal
  ReliefRemap remap;
  march_relief(field, viewer, no_fade(), &remap);
  const AssetView& v = a.view();
  size_t hidden = 0, free_seen = 0;
  for (size_t r = 0; r < v.texels.size; ++r) {
    const int i = int(v.texels[r].texel % size), j = int(v.texels[r].texel / size);
    if (j != 32) continue;
    const int si = int(v.texels[remap.source[r]].texel % size);
    if (i >= 36 && i < 56) {
      // On the block's top: shifted towards the viewer (+x) by 0.2 m * tan = ~9.6 texels.
      EXPECT_GT(si, i + 5) << i;
    } else if (i < 20) {
      EXPECT_EQ(si, i);  // far from the step on the low side: the proxy itself
      ++free_seen;
    } else if (i >= 24 && i < 30) {
      EXPECT_GE(si, 32) << i;  // the block's edge hides the low texels next to it
      ++hidden;
    }
  }
  EXPECT_GT(hidden, 0u);
  EXPECT_GT(free_seen, 0u);
}

TEST(ReliefMarch, SameRemapForAnyThreadCount) {
  AssetData d = relief_plane(128, [](int i, int j) { return 0.1f * std::sin(0.2f * float(i)) * std::cos(0.15f * float(j)); });
  Asset a = Asset::from_data(d);
  ReliefField field(a.view());
  ReliefRemap one, two;
  set_runtime_threads(1);
  march_relief(field, glm::vec3(1.f, -3.f, 0.5f), ReliefOptions{}, &one);
  set_runtime_threads(2);
  march_relief(field, glm::vec3(1.f, -3.f, 0.5f), ReliefOptions{}, &two);
  EXPECT_GT(one.moved, 0u);
  set_runtime_threads(0);
  EXPECT_EQ(one.source, two.source);
  EXPECT_EQ(one.moved, two.moved);
}

TEST(ReliefMarch, ZeroHeightsAndReliefOffPlayExactlyAsThePlainAsset) {
  AssetData d = relief_plane(32, [](int, int) { return 0.f; });
  AssetData plain = d;
  plain.heights.clear();
  Asset a = Asset::from_data(d), p = Asset::from_data(plain);
  const Camera view = test::arc_cameras(3)[2];
  for (BlendMode mode : {BlendMode::nearest, BlendMode::linear, BlendMode::fdi, BlendMode::fdi_paper}) {
    for (SeamStrategy strategy : {SeamStrategy::none, SeamStrategy::smooth}) {
      if (strategy != SeamStrategy::none && mode != BlendMode::fdi) continue;
      PlaybackOptions o;
      o.blend.mode = mode;
      o.seams.strategy = strategy;
      const Frame fp = render_single_view(p.view(), view, o);
      const Frame fa = render_single_view(a.view(), view, o);  // relief on, all heights 0
      EXPECT_EQ(fa.color.pixels, fp.color.pixels) << to_string(mode);
      o.relief.enabled = false;
      AssetData raised = d;
      for (float& h : raised.heights) h = 0.05f;
      Asset r = Asset::from_data(raised);
      const Frame fr = render_single_view(r.view(), view, o);  // relief off: the plain asset's frame
      EXPECT_EQ(fr.color.pixels, fp.color.pixels) << to_string(mode);
    }
  }
}

TEST(ReliefMarch, EveryModeShowsTheSourceRecordsSamples) {
  // nearest with relief: each texel shows exactly the nearest blend of its source record at the
  // source's displaced point, so a texel and its source agree in colour when the source is its own.
  AssetData d = relief_plane(64, [](int i, int) { return i >= 32 ? 0.1f : 0.f; });
  Asset a = Asset::from_data(d);
  ReliefField field(a.view());
  const glm::vec3 viewer(2.f, -3.f, 0.2f);
  ReliefRemap remap;
  march_relief(field, viewer, no_fade(), &remap);
  for (BlendMode mode : {BlendMode::nearest, BlendMode::linear, BlendMode::fdi, BlendMode::fdi_paper}) {
    BlendOptions o;
    o.mode = mode;
    ViewTexture with, identity;
    blend_view(a.view(), viewer, o, &with, glm::vec3(1, 0, 1), &remap);
    ReliefRemap id;
    id.source.resize(a.view().texels.size);
    id.position.resize(a.view().texels.size);
    for (size_t r = 0; r < id.source.size(); ++r) {
      id.source[r] = uint32_t(r);
      id.position[r] = field.displaced(r);
    }
    blend_view(a.view(), viewer, o, &identity, glm::vec3(1, 0, 1), &id);
    size_t compared = 0;
    for (size_t r = 0; r < remap.source.size(); ++r) {
      const uint32_t texel = a.view().texels[r].texel, source_texel = a.view().texels[remap.source[r]].texel;
      for (int c = 0; c < 3; ++c) EXPECT_EQ(with.rgb[3 * texel + c], identity.rgb[3 * source_texel + c]);
      EXPECT_EQ(with.state[texel], ViewTexture::kSeen);
      ++compared;
    }
    EXPECT_EQ(compared, a.view().texels.size);
  }
}

TEST(ReliefMarch, BeyondTheCamerasItMarchesAlongTheirDirections) {
  // The fixture's cameras stand on an arc at 0.3 m height, 4 m away, azimuths -40..40 degrees,
  // looking level at the plane; a plane 0.1 m proud (3.2 texels).
  const int size = 64;
  AssetData d = relief_plane(size, [&](int, int) { return 0.1f; });
  Asset a = Asset::from_data(d);
  const AssetView& v = a.view();
  ReliefField field(v);
  // The mean vertical shift (texels) of the source records over the plane's middle.
  auto vertical_shift = [&](const ReliefRemap& m) {
    double sum = 0;
    size_t n = 0;
    for (size_t r = 0; r < v.texels.size; ++r) {
      const int i = int(v.texels[r].texel % size), j = int(v.texels[r].texel / size);
      if (i < 16 || i >= 48 || j < 16 || j >= 48) continue;
      sum += double(int(v.texels[m.source[r]].texel / size) - j);
      ++n;
    }
    return sum / double(n);
  };
  ReliefRemap faded, full;
  // At a camera's own position: exactly the march without the fade.
  const glm::vec3 at_camera = glm::vec3(v.cameras[1].center());
  march_relief(field, at_camera, ReliefOptions{}, &faded);
  march_relief(field, at_camera, no_fade(), &full);
  EXPECT_EQ(faded.source, full.source);
  EXPECT_FLOAT_EQ(faded.mean_fade, 1.f);
  // Far above every camera (60 degrees up): the viewer's own direction would shift the plane by
  // 0.1 m * tan 60 = 5.5 texels; marched along the cameras' level directions it hardly shifts.
  const glm::vec3 above(0.f, -2.f, 3.5f);
  march_relief(field, above, ReliefOptions{}, &faded);
  march_relief(field, above, no_fade(), &full);
  EXPECT_FLOAT_EQ(faded.mean_fade, 0.f);
  EXPECT_GT(std::abs(vertical_shift(full)), 4.0);
  EXPECT_LT(std::abs(vertical_shift(faded)), 1.0);
  // In between (about 17 degrees above the arc): part of the way.
  march_relief(field, glm::vec3(0.f, -3.8f, 1.5f), ReliefOptions{}, &faded);
  EXPECT_GT(faded.mean_fade, 0.1f);
  EXPECT_LT(faded.mean_fade, 0.9f);
}

// The AVX-512 kernel (where the CPU has it) against the scalar march: the same sources and
// positions bit for bit, on a field with steps, a ramp, bumps, texels off the proxy and texels no
// camera sees, from viewers on the cameras' arc, beyond it (the aim turns), grazing and behind;
// and the same on that plane cut into two charts with a seam map (probes that cross it).
ReliefRemap march_with(detail::ReliefKernel kernel, const ReliefField& field, const glm::vec3& viewer,
                       const ReliefOptions& o) {
  detail::set_relief_kernel(kernel);
  ReliefRemap remap;
  march_relief(field, viewer, o, &remap);
  detail::set_relief_kernel(detail::ReliefKernel::best);
  return remap;
}

AssetData kernel_plane(bool two_charts) {
  const int size = 96;
  PlaneAssetSpec spec;
  spec.width = spec.height = size;
  spec.sample = test::random_samples(3);
  spec.on_proxy = [](int i, int j) { return !(i >= 60 && i < 66 && j >= 10 && j < 40) && !(i < 3 && j < 3); };
  spec.sees = [](int i, int j, int c) { return !(i >= 20 && i < 26 && j >= 50 && j < 58) || c == 99; };
  AssetData d = make_plane_asset(spec);
  for (const TexelRecord& t : d.texels) {
    const int i = int(t.texel % uint32_t(size)), j = int(t.texel / uint32_t(size));
    float h = 0.04f * std::sin(0.21f * float(i)) * std::cos(0.17f * float(j));
    if (i >= 40 && i < 56 && j >= 30 && j < 50) h = 0.12f;          // a block
    if ((i - 70) * (i - 70) + (j - 70) * (j - 70) < 100) h = -0.1f;  // a recess
    if (i >= 10 && i < 30 && j >= 70) h = 0.005f * float(i - 10);     // a ramp
    d.heights.push_back(h);
  }
  d.relief_range = 0.2f;
  if (two_charts) test::split_into_two_charts(&d, size, 48, 5, 0, size);
  return d;
}

TEST(ReliefKernel, TheVectorMarchGivesTheScalarMarchsBits) {
  if (std::string(detail::relief_kernel_name()) != "avx512") GTEST_SKIP() << "no AVX-512 on this CPU: the scalar march alone runs";
  for (bool two_charts : {false, true}) {
    Asset a = Asset::from_data(kernel_plane(two_charts));
    ReliefField field(a.view());
    ASSERT_TRUE(field.has_relief());
    ASSERT_EQ(field.crosses_seams(), two_charts);
    const std::vector<glm::vec3> viewers = {
        glm::vec3(a.view().cameras[1].center()),  // a camera
        {0.5f, -3.f, 0.3f}, {-2.5f, -2.5f, 0.4f},  // between and beside the cameras
        {0.f, -2.f, 3.5f}, {0.f, -3.8f, 1.5f},      // above them: the aim turns
        {4.f, -0.3f, 0.f}, {0.f, 2.f, 0.f},        // grazing, behind the plane
        {0.f, -1e-7f, 0.f}};                        // on the plane
    size_t moved = 0;
    for (const glm::vec3& viewer : viewers)
      for (const ReliefOptions& o : {ReliefOptions{}, no_fade()}) {
        const ReliefRemap scalar = march_with(detail::ReliefKernel::scalar, field, viewer, o);
        const ReliefRemap vector = march_with(detail::ReliefKernel::best, field, viewer, o);
        ASSERT_EQ(vector.source, scalar.source) << "two charts " << two_charts << ", viewer " << viewer.x << "," << viewer.y << "," << viewer.z;
        ASSERT_EQ(std::memcmp(vector.position.data(), scalar.position.data(), scalar.position.size() * sizeof(glm::vec3)), 0);
        EXPECT_EQ(vector.moved, scalar.moved);
        EXPECT_EQ(vector.mean_fade, scalar.mean_fade);
        moved += scalar.moved;
        std::vector<uint32_t> records, vs, ss;  // march_records over every record, in a scrambled order
        for (size_t r = 0; r < a.view().texels.size; ++r) records.push_back(uint32_t((r * 7919) % a.view().texels.size));
        detail::set_relief_kernel(detail::ReliefKernel::scalar);
        march_records(field, viewer, o, records, &ss);
        detail::set_relief_kernel(detail::ReliefKernel::best);
        march_records(field, viewer, o, records, &vs);
        ASSERT_EQ(vs, ss);
      }
    EXPECT_GT(moved, 10000u);  // the march moves records: the comparison is not of identities
  }
}

TEST(ReliefSwitch, ParsesOnAndOffOnly) {
  bool on = false;
  EXPECT_TRUE(parse_relief_switch("on", &on));
  EXPECT_TRUE(on);
  EXPECT_TRUE(parse_relief_switch("off", &on));
  EXPECT_FALSE(on);
  EXPECT_FALSE(parse_relief_switch("auto", &on));
}

}  // namespace
}  // namespace machtex
