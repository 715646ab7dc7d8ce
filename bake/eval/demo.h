#pragma once
// `machtex demo`: the pipeline on a built-in scene, measured, in two sizes.
//
// The default (about a minute on two cores) shows the method: it synthesises the façade
// (bake/synth/capture.h), bakes it (bake/pipeline.h), plays the novel camera path through the
// runtime's playback object in nearest, linear and fdi, reproduces the paper's Figure 5
// cross-fade, renders the flat scene's capture cameras back against their own photos, and
// measures bake and runtime throughput against their baselines (raw Embree rays, memory copy
// bandwidth) in the same run.
//
// `full` adds the study: the paper's fdi-paper and the seam strategies (with and without
// temporal state, against their targets), the angular weights, the fdi width sweep, the hole
// fill, and the three scenes linear t_n blending exists for.
//
// It writes DIR/report.json, the capture, the assets, plots and images; progress goes to the
// callbacks as it runs. The report's keys, their types and when each is present:
// docs/demo-report.md, whose tables CTest checks the demo fixtures' reports against.

#include <functional>
#include <string>
#include <vector>

#include "geometry/facade.h"
#include "runtime/blend.h"
#include "runtime/progress.h"
#include "runtime/status.h"

namespace machtex {

struct DemoOptions {
  std::string out_dir = "demo-out";
  bool full = false;   // the whole study (above); the default runs the short demo
  bool quick = false;  // small photos and frames: checks the plumbing in seconds, but at that
                       // size the figures do not show the method
  SceneKind scene = SceneKind::facade;
  int k = BlendOptions{}.k;                    // cameras blended per texel
  float fdi_width = BlendOptions{}.fdi_width;  // the fdi width W of every fdi mode but the sweep
  // Path modes played beyond nearest, linear and fdi in the short demo ("fdi-paper",
  // "fdi+smooth", "fdi+cut"); `full` plays them all.
  std::vector<std::string> extra_modes;
  std::vector<float> width_sweep = {0.f, 0.1f, 0.3f, 1.f};  // full: fdi widths swept
  bool write_images = true;
  bool scenes = true;  // full: also play facade-levels, facade-specular, facade-light
  // Also bake the scene with relief (bake/relief.h) and play nearest, linear and fdi on it with the
  // runtime's parallax (runtime/relief.h) along the same path, in the same run. The command line
  // turns it on with --full (its height search is most of a full-size bake's time, too much
  // for the short demo) or --relief.
  bool relief = false;
  // Also bake the scene into the volume texture space (the voxels of its proxy's surface,
  // facade-volume.mtex) and play nearest, linear and fdi on it along the same path, and fdi on the
  // proxy cut 16 times finer (one asset, another mesh), in the same run. The command line turns
  // it on with --texture-space volume, and --full.
  bool volume = false;
};
// An error naming the option for a bad one (k, width, an unknown extra mode).
Status validate(const DemoOptions& options);

// The path modes the short demo can add (extra_modes), in report order.
const std::vector<std::string>& demo_extra_mode_names();

struct DemoResult {
  std::string table;        // the short human summary
  std::string report_path;  // DIR/report.json
  double seconds = 0;
};

// `step` is told, in a line, each step as it starts ("capture: facade, 8 photos 1024x768, ...")
// and the total at the end; `progress` reports the long stages inside the steps.
using DemoStepFn = std::function<void(const std::string& line)>;
Result<DemoResult> run_demo(const DemoOptions& options, const ProgressFn& progress = {},
                            const DemoStepFn& step = {});

}  // namespace machtex
