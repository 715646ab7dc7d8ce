// `machtex demo` end to end, on the reports of two runs that CTest makes once, as the fixture
// "demo" (tests/CMakeLists.txt), before any test here runs:
//   - the short demo with the seam strategies added (MACHTEX_DEMO_DIR): the project's headline
//     claims on the façade, asserted with margins measured when they were written;
//   - the full study at the quick size (MACHTEX_DEMO_FULL_DIR): every report key it has.

#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "runtime/file_util.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The claims, measured on the façade path (48 frames 1280x720, ulr weights, k = 2) when these
// tests were written:
//   spurious Mach bands: nearest 2682, linear 2818, fdi 2716 (fdi must not exceed linear);
//   Mach band F1: linear 0.874, fdi 0.881 (fdi must not fall below linear);
//   popping (p95): linear 0.0159, fdi 0.0438 = 2.76x linear's: fdi takes t_m from one camera
//   and pops more; it must not pop more than that ratio allows, with kPoppingMargin;
//   fdi+smooth 0.0135 and fdi+cut 0.0136, 0.31x fdi's: the strategies' reason to exist;
//   flat wall, capture views rendered back: 37.59 dB at the worst view.
constexpr double kFdiPoppingOverLinear = 2.76;  // measured
constexpr double kPoppingMargin = 1.1;          // run-to-run slack on popping ratios
constexpr double kStrategyPoppingOverFdi = 0.7;  // the seam issue's target (measured 0.31)
constexpr double kFlatPsnrMin = 35.0;            // dB (measured 37.59)

json read_report(const std::string& dir) {
  auto text = read_text_file(dir + "/report.json");
  EXPECT_TRUE(text) << text.message() << " (the fixture demo_run did not write it)";
  return text ? json::parse(*text) : json();
}
const json& short_report() {
  static const json r = read_report(MACHTEX_DEMO_DIR);
  return r;
}
const json& full_report() {
  static const json r = read_report(MACHTEX_DEMO_FULL_DIR);
  return r;
}
double mode_value(const json& r, const char* mode, const char* key) {
  return r["path"]["modes"][mode][key].get<double>();
}

TEST(Demo, FdiHasNoMoreSpuriousMachBandsThanLinear) {
  const json& r = short_report();
  ASSERT_FALSE(r.is_null());
  EXPECT_LE(mode_value(r, "fdi", "spurious_mach_bands_mean"), mode_value(r, "linear", "spurious_mach_bands_mean"));
}

TEST(Demo, FdiHasAMachBandF1NoLowerThanLinear) {
  const json& r = short_report();
  ASSERT_FALSE(r.is_null());
  EXPECT_GE(mode_value(r, "fdi", "mach_f1_mean"), mode_value(r, "linear", "mach_f1_mean"));
}

TEST(Demo, FdiPopsNoMoreThanItDidAgainstLinear) {
  const json& r = short_report();
  ASSERT_FALSE(r.is_null());
  EXPECT_LE(mode_value(r, "fdi", "popping"),
            mode_value(r, "linear", "popping") * kFdiPoppingOverLinear * kPoppingMargin);
}

TEST(Demo, SeamStrategiesPopFarLessThanFdi) {
  const json& r = short_report();
  ASSERT_FALSE(r.is_null());
  for (const char* mode : {"fdi+smooth", "fdi+cut"})
    EXPECT_LE(mode_value(r, mode, "popping"), kStrategyPoppingOverFdi * mode_value(r, "fdi", "popping")) << mode;
}

TEST(Demo, FlatCaptureViewsReproduceTheirPhotos) {
  const json& r = short_report();
  ASSERT_FALSE(r.is_null());
  EXPECT_GE(r["capture_views"]["psnr_min"].get<double>(), kFlatPsnrMin);
}

// The short demo's report keeps the keys of what it runs.
TEST(Demo, ShortReportHasTheKeysOfWhatItRuns) {
  const json& r = short_report();
  ASSERT_FALSE(r.is_null());
  EXPECT_FALSE(r["full"].get<bool>());
  for (const char* k : {"name", "photos", "photo_size", "proxy"}) EXPECT_TRUE(r["scene"].contains(k)) << k;
  for (const char* k : {"width", "height", "valid_texels"}) EXPECT_TRUE(r["atlas"].contains(k)) << k;
  for (const char* k : {"seconds", "visible_samples", "rays", "rays_per_second", "raw_embree_rays_per_second", "asset_bytes"})
    EXPECT_TRUE(r["bake"].contains(k)) << k;
  for (const char* k : {"alpha", "linear", "fdi"}) {
    ASSERT_TRUE(r["crossfade"].contains(k)) << k;
    EXPECT_EQ(r["crossfade"][k].size(), 21u) << k;
  }
  EXPECT_EQ(r["path"]["weights"], "ulr");
  EXPECT_EQ(r["path"]["frames"].get<int>(), 48);
  for (const char* mode : {"nearest", "linear", "fdi", "fdi+smooth", "fdi+cut"})
    for (const char* k : {"mach_bands_mean", "spurious_mach_bands_mean", "mach_f1_mean", "edge_fidelity_mean", "psnr_mean",
                          "ssim_mean", "popping", "transition_spurious_mean", "seams", "temporal"})
      EXPECT_TRUE(r["path"]["modes"][mode].contains(k)) << mode << "." << k;
  EXPECT_FALSE(r["path"]["modes"].contains("fdi-paper")) << "not asked for";
  EXPECT_TRUE(r["capture_views"].contains("psnr_min"));
  for (const char* k : {"atlas_texels", "cameras", "views_per_second", "blend_bytes_per_second", "memcpy_bytes_per_second"})
    EXPECT_TRUE(r["runtime"].contains(k)) << k;
  for (const char* k : {"path_angular", "fdi_width_sweep", "holes", "scenes"}) EXPECT_FALSE(r.contains(k)) << k << " is --full's";
  EXPECT_FALSE(r.contains("relief")) << "the short demo bakes no relief unless asked";
}

// The relief rows (played in the full study at the quick size): the relief bake against the
// plain one, the heights against the truth, the three modes with parallax, the march's cost.
TEST(Demo, FullReportHasTheReliefRows) {
  const json& r = full_report();
  ASSERT_TRUE(r.contains("relief"));
  const json& rl = r["relief"];
  for (const char* k : {"seconds", "relief_seconds", "asset_bytes", "range", "confident_texels", "plain_seconds",
                        "plain_asset_bytes"})
    EXPECT_TRUE(rl["bake"].contains(k)) << k;
  // The self-check keeps heights on the façade (its recesses, pilasters and cornice) and finds
  // that they lower the held-out error; on the flat wall, its own proxy, it keeps none.
  const json& sc = rl["self_check"];
  EXPECT_GT(sc["kept_regions"].get<size_t>(), 0u);
  EXPECT_LT(sc["heldout_rms_kept"].get<double>(), sc["heldout_rms_proxy"].get<double>());
  EXPECT_EQ(rl["flat"]["self_check"]["kept_regions"].get<size_t>(), 0u);
  EXPECT_GE(rl["flat"]["within_one_texel"].get<double>(), 0.99);
  // Heights against the true geometry, at the quick size (measured 0.7 texels at the median).
  EXPECT_GT(rl["height_error"]["texels"].get<size_t>(), 0u);
  EXPECT_LE(rl["height_error"]["median_texels"].get<double>(), 2.0);
  for (const char* mode : {"nearest", "linear", "fdi"})
    for (const char* k : {"spurious_mach_bands_mean", "psnr_mean", "mach_f1_mean", "popping"})
      EXPECT_TRUE(rl["modes"][mode].contains(k)) << mode << "." << k;
  EXPECT_GT(rl["blend_cost_ratio"].get<double>(), 0.0);
}

// The volume rows (played in the full study at the quick size): the façade baked into the voxels
// of its proxy plays the atlas asset's path figures, on its proxy and on the proxy cut 16x finer.
// Measured at the quick size: fdi 21.23 dB against the atlas's 21.24, spurious bands 110 against
// 106, the same on the finer mesh; 15.8 bytes per sample against 15.6.
TEST(Demo, FullReportHasTheVolumeRows) {
  const json& r = full_report();
  ASSERT_TRUE(r.contains("volume"));
  const json& vb = r["volume"]["bake"];
  for (const char* k : {"seconds", "voxels", "bricks", "asset_bytes", "samples", "bytes_per_sample", "atlas_seconds",
                        "atlas_texels", "atlas_asset_bytes", "atlas_bytes_per_sample", "fine_mesh_triangles",
                        "proxy_triangles"})
    EXPECT_TRUE(vb.contains(k)) << k;
  EXPECT_LE(vb["bytes_per_sample"].get<double>(), 1.1 * vb["atlas_bytes_per_sample"].get<double>());
  EXPECT_EQ(vb["fine_mesh_triangles"].get<size_t>(), 256u * vb["proxy_triangles"].get<size_t>());
  const json& vm = r["volume"]["modes"];
  for (const char* mode : {"nearest", "linear", "fdi"}) {
    const double atlas = mode_value(r, mode, "psnr_mean"), volume = vm[mode]["psnr_mean"].get<double>();
    EXPECT_NEAR(volume, atlas, 0.3) << mode;
    EXPECT_LE(vm[mode]["spurious_mach_bands_mean"].get<double>(), 1.05 * mode_value(r, mode, "spurious_mach_bands_mean") + 2.0)
        << mode;
  }
  EXPECT_NEAR(vm["fdi/fine"]["psnr_mean"].get<double>(), vm["fdi"]["psnr_mean"].get<double>(), 0.1);
}

TEST(Demo, OrbitFramesWithReliefAreNoWorseThanWithout) {
  // Off the path and up to 30 degrees beyond the photos, where unchecked heights tore. Measured at
  // the quick size: PSNR higher with relief in every mode (fdi 16.43 -> 16.77 dB); spurious Mach
  // bands lower for nearest and fdi and 2% higher for linear (320 -> 327 pixels; at the full size
  // lower in every mode, docs/benchmarks.md "The demo with relief"), within this test's 5%.
  const json& r = full_report();
  ASSERT_TRUE(r.contains("orbit"));
  const json& m = r["orbit"]["modes"];
  EXPECT_GT(r["orbit"]["frames"].get<size_t>(), 0u);
  for (const std::string mode : {"nearest", "linear", "fdi"}) {
    const json &off = m[mode], &on = m[mode + "/relief"];
    EXPECT_GE(on["psnr_mean"].get<double>(), off["psnr_mean"].get<double>()) << mode;
    EXPECT_LE(on["spurious_mach_bands_mean"].get<double>(), 1.05 * off["spurious_mach_bands_mean"].get<double>()) << mode;
  }
}

// The full study keeps every key it had before the short demo existed.
TEST(Demo, FullReportHasEveryKey) {
  const json& r = full_report();
  ASSERT_FALSE(r.is_null());
  EXPECT_TRUE(r["full"].get<bool>());
  for (const char* mode : {"nearest", "linear", "fdi"})
    for (const char* k : {"mach_bands_mean", "spurious_mach_bands_mean", "mach_f1_mean", "edge_fidelity_mean",
                          "psnr_mean", "ssim_mean", "popping"})
      EXPECT_TRUE(r["path_angular"]["modes"][mode].contains(k)) << "angular " << mode << "." << k;
  for (const char* mode : {"nearest", "linear", "fdi", "fdi-paper", "fdi+smooth", "fdi+cut"})
    for (const char* k : {"spurious_mach_bands_mean", "psnr_mean", "popping", "transition_spurious_mean", "seams", "temporal"})
      EXPECT_TRUE(r["path"]["modes"][mode].contains(k)) << mode << "." << k;
  EXPECT_EQ(r["path"]["modes"]["fdi+cut"]["seams"], "cut");
  EXPECT_EQ(r["path"]["modes"]["fdi+smooth"]["mode"], "fdi+smooth");
  EXPECT_TRUE(r["path"]["modes"]["fdi+smooth"]["temporal"].get<bool>());
  EXPECT_FALSE(r["path"]["modes"]["fdi"]["temporal"].get<bool>());
  for (const char* mode : {"fdi+smooth", "fdi+cut"}) {
    EXPECT_FALSE(r["path"]["strategies_without_temporal"][mode]["temporal"].get<bool>()) << mode;
    EXPECT_GT(r["runtime"]["strategies"][mode]["ratio_to_fdi"].get<double>(), 0.0) << mode;
    for (const char* k : {"spurious_ratio", "popping_ratio", "psnr_difference", "transition_spurious_ratio",
                          "blend_cost_ratio", "targets_met", "stretch_met"})
      EXPECT_TRUE(r["targets"][mode].contains(k)) << mode << "." << k;
  }
  for (const char* scene : {"facade-levels", "facade-specular", "facade-light"}) {
    const json& sc = r["scenes"][scene];
    for (const char* mode : {"nearest", "linear", "fdi", "fdi-paper", "fdi+smooth", "fdi+cut"})
      for (const char* k : {"spurious_mach_bands_mean", "psnr_mean", "popping"})
        EXPECT_TRUE(sc["modes"][mode].contains(k)) << scene << "." << mode << "." << k;
    for (const char* mode : {"fdi", "fdi+smooth", "fdi+cut"})
      EXPECT_TRUE(sc["modes"][mode].contains("as_smooth_as_linear")) << scene << "." << mode;
    EXPECT_TRUE(sc.contains("fdi_and_strategies_as_smooth_as_linear")) << scene;
  }
  EXPECT_FALSE(r["scenes"]["facade-light"]["equalize_exposure"].get<bool>());
  EXPECT_EQ(r["scenes"]["facade-light"]["photo_sun_scales"].size(), r["scenes"]["facade-light"]["photos"].get<size_t>());
  EXPECT_GT(r["holes"]["texels"].get<size_t>(), 0u);
  EXPECT_EQ(r["holes"]["fillable_texels"], r["holes"]["texels"]);
  for (const char* k : {"psnr_filled_mean", "psnr_photos_same_pixels_mean", "filled_pixels_mean", "fill_ms"})
    EXPECT_TRUE(r["holes"].contains(k)) << k;
  EXPECT_GE(r["fdi_width_sweep"]["ulr"].size(), 4u);
  EXPECT_GE(r["fdi_width_sweep"]["angular"].size(), 4u);
}

TEST(Demo, FiguresMeetTheirMeasuredFloors) {
  for (const json* rp : {&short_report(), &full_report()}) {
    const json& r = *rp;
    ASSERT_FALSE(r.is_null());
    // Every valid texel's 32 bytes plus 10 bytes per sample bound the asset (plus a small header).
    const double budget = 10.0 * r["bake"]["visible_samples"].get<double>() + 32.0 * r["atlas"]["valid_texels"].get<double>();
    EXPECT_LE(r["bake"]["asset_bytes"].get<double>(), budget + 64 * 1024);
    EXPECT_GE(r["bake"]["rays"].get<double>(), r["bake"]["visible_samples"].get<double>());
    // A cross-fade's ends are single photographs: linear and fdi agree there.
    EXPECT_EQ(r["crossfade"]["linear"][0], r["crossfade"]["fdi"][0]);
    EXPECT_EQ(r["crossfade"]["linear"][20], r["crossfade"]["fdi"][20]);
    // The path in every main mode, against floors under what was measured when this was written
    // (the short demo / the quick full study): PSNR 19.65-20.26 / 21.0-21.55 dB, SSIM
    // 0.839-0.840 / 0.830-0.835, Mach band F1 0.874-0.883 / 0.968-0.972. A regression of the bake
    // or the blend that costs a dB, a few hundredths of SSIM or of F1 fails here.
    for (const char* mode : {"nearest", "linear", "fdi"}) {
      const json& m = r["path"]["modes"][mode];
      EXPECT_GT(m["psnr_mean"].get<double>(), 18.5) << mode;
      EXPECT_GT(m["ssim_mean"].get<double>(), 0.80) << mode;
      EXPECT_GT(m["mach_f1_mean"].get<double>(), 0.84) << mode;
    }
  }
}

TEST(Demo, WritesImagesPlotsAndAReadableAsset) {
  const std::string dir = MACHTEX_DEMO_DIR;
  for (const char* f : {"report.json", "crossfade.svg", "path_spurious.svg", "facade.mtex", "flat.mtex", "capture/cameras.json",
                        "capture/path/cameras.json", "capture/proxy.obj"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  EXPECT_TRUE(fs::exists(std::string(MACHTEX_DEMO_FULL_DIR) + "/fdi_width_sweep.svg"));
  size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(dir + "/images")) pngs += e.path().extension() == ".png";
  EXPECT_GE(pngs, 20u);
  // The asset plays in the stand-alone player, and the cross-fade command reads it.
  const std::string out = test::scratch_dir();
  auto play = test::run_command(std::string(MACHTEX_PLAYER) + " " + dir + "/facade.mtex --cameras " + dir +
                                "/capture/path/cameras.json --camera path_000 --mode fdi --out " + out + "/play");
  EXPECT_EQ(play.exit_code, 0) << play.err;
  EXPECT_TRUE(fs::exists(out + "/play/path_000.png"));
  auto xf = test::run_command(std::string(MACHTEX_TOOL) + " crossfade " + dir + "/facade.mtex --out " + out + "/xf");
  EXPECT_EQ(xf.exit_code, 0) << xf.err;
  EXPECT_TRUE(fs::exists(out + "/xf/crossfade.svg"));
}

TEST(DemoCommand, BadOptionsFailCleanly) {
  const std::string out = test::scratch_dir() + "/d";
  const std::string demo = std::string(MACHTEX_TOOL) + " demo --quick --out " + out;
  test::expect_clean_failure(test::run_command(demo + " --scene nowhere"), "unknown scene", out);
  test::expect_clean_failure(test::run_command(demo + " --modes nearest,fdi+blur"), "--modes: 'fdi+blur'", out);
  test::expect_clean_failure(test::run_command(demo + " --k 0"), "--k: k (cameras blended) must be between 1 and", out);
  test::expect_clean_failure(test::run_command(demo + " --fdi-width -1"), "--fdi-width: fdi width must be", out);
  test::expect_clean_failure(test::run_command(demo + " --relief --no-relief"), "contradict", out);
}

}  // namespace
}  // namespace machtex
