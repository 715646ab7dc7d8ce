// `machtex demo --quick` end to end: the report has every key the issue asks for, with values
// that hold by construction, and the flat scene's capture views come back at PSNR >= 30 dB.

#include <gtest/gtest.h>

#include <filesystem>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "runtime/file_util.h"

namespace machtex {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class QuickDemo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: CTest runs each test case in its own process, possibly in parallel.
    dir_ = new std::string(std::string(MACHTEX_BINARY_DIR) + "/test-scratch/quick-demo-" + std::to_string(::getpid()));
    fs::remove_all(*dir_);
    result_ = new test::CommandResult(test::run_command(std::string(MACHTEX_TOOL) + " demo --quick --out " + *dir_));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete result_;
  }
  static json report() {
    auto text = read_text_file(*dir_ + "/report.json");
    EXPECT_TRUE(text) << text.message();
    return text ? json::parse(*text) : json();
  }
  static std::string* dir_;
  static test::CommandResult* result_;
};
std::string* QuickDemo::dir_ = nullptr;
test::CommandResult* QuickDemo::result_ = nullptr;

TEST_F(QuickDemo, RunsAndPrintsTheTable) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  for (const char* s : {"nearest", "linear", "fdi", "views/s", "min PSNR", "report"})
    EXPECT_NE(result_->out.find(s), std::string::npos) << s << " missing from:\n" << result_->out;
}

TEST_F(QuickDemo, ReportHasTheRequiredKeys) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const json r = report();
  for (const char* k : {"name", "photos", "photo_size", "proxy"}) EXPECT_TRUE(r["scene"].contains(k)) << k;
  for (const char* k : {"width", "height", "valid_texels"}) EXPECT_TRUE(r["atlas"].contains(k)) << k;
  for (const char* k : {"seconds", "visible_samples", "rays", "rays_per_second", "raw_embree_rays_per_second", "asset_bytes"})
    EXPECT_TRUE(r["bake"].contains(k)) << k;
  for (const char* k : {"alpha", "linear", "fdi"}) {
    ASSERT_TRUE(r["crossfade"].contains(k)) << k;
    EXPECT_EQ(r["crossfade"][k].size(), 21u) << k;
  }
  EXPECT_EQ(r["path"]["weights"], "ulr");
  EXPECT_GE(r["path"]["frames"].get<int>(), 2);
  for (const char* mode : {"nearest", "linear", "fdi"})
    for (const char* k : {"mach_bands_mean", "spurious_mach_bands_mean", "mach_f1_mean", "edge_fidelity_mean",
                          "psnr_mean", "ssim_mean", "popping"}) {
      EXPECT_TRUE(r["path"]["modes"][mode].contains(k)) << mode << "." << k;
      EXPECT_TRUE(r["path_angular"]["modes"][mode].contains(k)) << "angular " << mode << "." << k;
    }
  // The seam strategies and the paper's own scheme, with the transition count; the strategies
  // also without temporal state, their cost against fdi and the targets.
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
  // The scenes linear t_n blending exists for, in the main modes, with the smoothness check.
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
  // The hole experiment: made-unseen texels, all fillable, measured against the truth.
  EXPECT_GT(r["holes"]["texels"].get<size_t>(), 0u);
  EXPECT_EQ(r["holes"]["fillable_texels"], r["holes"]["texels"]);
  for (const char* k : {"psnr_filled_mean", "psnr_photos_same_pixels_mean", "filled_pixels_mean", "fill_ms"})
    EXPECT_TRUE(r["holes"].contains(k)) << k;
  EXPECT_TRUE(r["capture_views"].contains("psnr_min"));
  for (const char* k : {"atlas_texels", "cameras", "views_per_second", "blend_bytes_per_second", "memcpy_bytes_per_second"})
    EXPECT_TRUE(r["runtime"].contains(k)) << k;
  EXPECT_GE(r["fdi_width_sweep"]["ulr"].size(), 4u);
}

TEST_F(QuickDemo, FiguresHoldByConstruction) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  const json r = report();
  // Every valid texel's 32 bytes plus 10 bytes per sample bound the asset (plus a small header).
  const double budget = 10.0 * r["bake"]["visible_samples"].get<double>() + 32.0 * r["atlas"]["valid_texels"].get<double>();
  EXPECT_LE(r["bake"]["asset_bytes"].get<double>(), budget + 64 * 1024);
  EXPECT_EQ(r["bake"]["rays"].get<double>() >= r["bake"]["visible_samples"].get<double>(), true);
  // A cross-fade's ends are single photographs: linear and fdi agree there.
  EXPECT_EQ(r["crossfade"]["linear"][0], r["crossfade"]["fdi"][0]);
  EXPECT_EQ(r["crossfade"]["linear"][20], r["crossfade"]["fdi"][20]);
  for (const char* mode : {"nearest", "linear", "fdi"}) {
    const json& m = r["path"]["modes"][mode];
    EXPECT_GE(m["mach_f1_mean"].get<double>(), 0.0);
    EXPECT_LE(m["mach_f1_mean"].get<double>(), 1.0);
    EXPECT_GT(m["psnr_mean"].get<double>(), 10.0);
    EXPECT_LE(m["ssim_mean"].get<double>(), 1.0);
    EXPECT_GE(m["popping"].get<double>(), 0.0);
  }
  // The correctness check of conventions, sampling and weights: each capture camera of the flat
  // scene reproduces its own photo.
  EXPECT_GE(r["capture_views"]["psnr_min"].get<double>(), 30.0);
}

TEST_F(QuickDemo, WritesImagesPlotsAndAReadableAsset) {
  ASSERT_EQ(result_->exit_code, 0) << result_->err;
  for (const char* f : {"crossfade.svg", "fdi_width_sweep.svg", "path_spurious.svg", "facade.mtex", "capture/cameras.json",
                        "capture/path/cameras.json", "capture/proxy.obj"})
    EXPECT_TRUE(fs::exists(*dir_ + "/" + f)) << f;
  size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(*dir_ + "/images")) pngs += e.path().extension() == ".png";
  EXPECT_GE(pngs, 20u);
  // The asset plays in the stand-alone player, and the cross-fade command reads it.
  auto play = test::run_command(std::string(MACHTEX_PLAYER) + " " + *dir_ + "/facade.mtex --cameras " + *dir_ +
                                "/capture/path/cameras.json --mode fdi --out " + *dir_ + "/play");
  EXPECT_EQ(play.exit_code, 0) << play.err;
  EXPECT_TRUE(fs::exists(*dir_ + "/play/path_000.png"));
  auto xf = test::run_command(std::string(MACHTEX_TOOL) + " crossfade " + *dir_ + "/facade.mtex --out " + *dir_ + "/xf");
  EXPECT_EQ(xf.exit_code, 0) << xf.err;
  EXPECT_TRUE(fs::exists(*dir_ + "/xf/crossfade.svg"));
}

TEST(DemoCommand, BadOptionsFailCleanly) {
  auto r = test::run_command(std::string(MACHTEX_TOOL) + " demo --quick --scene nowhere --out " + test::scratch_dir() + "/d");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("unknown scene"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace machtex
