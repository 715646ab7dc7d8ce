#pragma once
// `machtex demo`: the whole pipeline on the built-in façade, measured. Synthesises the scene
// (bake/synth/capture.h), bakes it (bake/pipeline.h), plays the novel camera path through the runtime's
// playback object in every blend mode and both weightings, sweeps the fdi width, reproduces the
// paper's Figure 5 cross-fade, checks the flat scene's capture views, measures bake and runtime
// throughput against their baselines, and writes DIR/report.json, images and plots.

#include <string>
#include <vector>

#include "geometry/facade.h"
#include "runtime/blend.h"
#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex {

struct DemoOptions {
  std::string out_dir = "demo-out";
  bool quick = false;                // small images and few frames (for tests)
  SceneKind scene = SceneKind::facade;
  int k = 2;                         // cameras blended per texel
  float fdi_width = BlendOptions{}.fdi_width;  // the fdi width W of every fdi mode but the sweep
  std::vector<float> width_sweep = {0.f, 0.1f, 0.3f, 1.f};
  bool write_images = true;
  bool scenes = true;                // also play facade-levels, facade-specular, facade-light
};

struct DemoResult {
  std::string table;        // the short human summary
  std::string report_path;  // DIR/report.json
  double seconds = 0;
};

Result<DemoResult> run_demo(const DemoOptions& options, const ProgressFn& progress = {});

}  // namespace machtex
