// The metrics (bake/eval/metrics.h), capture of the built-in scenes (bake/synth/capture.h), the
// bake of a capture, and the evaluation harness (bake/eval/experiment.h): machtex.experiment.

#include <cmath>

#include "bake/eval/experiment.h"
#include "bake/eval/metrics.h"
#include "bake/image_filters.h"
#include "bake/pipeline.h"
#include "bake/synth/capture.h"
#include "geometry/facade.h"
#include "py_bind_types.h"
#include "py_common.h"
#include "runtime/io/camera_json.h"
#include "runtime/io/image_io.h"

namespace machtex::py {

std::shared_ptr<TmStrategy> strategy_from(const pyb::object& strategy, PlaybackOptions* options);  // py_strategy.cpp

using pyb::arg;

namespace {

MachBandOptions mach_options(float sigma, float threshold, float match_radius) {
  if (!(sigma > 0.f) || !(sigma <= 20.f)) raise("sigma must be in (0, 20] pixels");
  if (!(threshold >= 0.f) || !std::isfinite(threshold)) raise("threshold must be a finite number >= 0");
  if (!(match_radius >= 0.f) || !(match_radius <= 64.f)) raise("match_radius must be in [0, 64] pixels");
  MachBandOptions o;
  o.sigma = sigma;
  o.threshold = threshold;
  o.match_radius = match_radius;
  return o;
}

void same_size(const Image& a, const Image& b, const char* what) {
  if (a.width != b.width || a.height != b.height || a.channels != b.channels)
    raise(std::string(what) + ": the images differ in size (" + std::to_string(a.width) + "x" + std::to_string(a.height) +
          "x" + std::to_string(a.channels) + " against " + std::to_string(b.width) + "x" + std::to_string(b.height) + "x" +
          std::to_string(b.channels) + ")");
}

pyb::dict comparison_dict(const MachComparison& c) {
  pyb::dict d;
  d["mach_bands"] = c.count;
  d["truth_mach_bands"] = c.truth_count;
  d["spurious"] = c.spurious;
  d["missing"] = c.missing;
  d["precision"] = c.precision;
  d["recall"] = c.recall;
  d["mach_f1"] = c.f1;
  d["edge_fidelity"] = c.edge_fidelity;
  return d;
}

pyb::dict frame_dict(const FrameMetrics& m) {
  pyb::dict d = comparison_dict(m.mach);
  d["psnr"] = m.psnr;
  d["ssim"] = m.ssim;
  return d;
}

pyb::dict popping_dict(const Popping& p) {
  pyb::dict d;
  d["fractions"] = p.fractions;
  d["percentile_95"] = p.percentile_95;
  d["mean"] = p.mean;
  return d;
}

// machtex.MachBands.
void bind_mach_bands(pyb::module_& m) {
  pyb::class_<MachBands>(m, "MachBands",
                         "The Mach band response of one image (bake/eval/metrics.h): response L = sigma^2 Laplacian(G_sigma * Y)\n"
                         "(H, W) float32; bands (H, W) bool, the Mach band pixels inside the eroded mask; eroded (H, W) bool,\n"
                         "that mask; count, eroded_count; edge_energy = mean |L| over the eroded mask.")
      .def_property_readonly("response", [](const pyb::object& self) {
        MachBands& b = self.cast<MachBands&>();
        return view_of(b.response.pixels.data(), {b.response.height, b.response.width}, self);
      })
      .def_property_readonly("bands", [](const pyb::object& self) {
        MachBands& b = self.cast<MachBands&>();
        return view(pyb::dtype("bool"), {b.response.height, b.response.width}, {b.response.width, 1}, b.bands.data(), self);
      })
      .def_property_readonly("eroded", [](const pyb::object& self) {
        MachBands& b = self.cast<MachBands&>();
        return view(pyb::dtype("bool"), {b.response.height, b.response.width}, {b.response.width, 1}, b.eroded.data(), self);
      })
      .def_readonly("count", &MachBands::count)
      .def_readonly("eroded_count", &MachBands::eroded_count)
      .def_readonly("edge_energy", &MachBands::edge_energy);
}

// The metric functions: Mach bands, their comparison, PSNR, SSIM, frame metrics, percentile.
void bind_metric_functions(pyb::module_& m) {
  m.def(
      "srgb_luma", [](const pyb::handle& image) { return from_image(fast_srgb_luma(to_image(image, 0, "image"))); },
      arg("image"),
      "Linear-light RGB (H, W, 3) or grey (H, W) -> sRGB-encoded Rec. 709 luma (H, W) in [0, 1], as the metrics\n"
      "read it (the fast encoding, |error| < 2e-6).");
  m.def(
      "mach_bands",
      [](const pyb::handle& luma, const pyb::handle& mask, float sigma, float threshold) {
        const Image y = to_image(luma, 1, "luma");
        return mach_bands(y, to_mask(mask, y.width, y.height, "mask"), mach_options(sigma, threshold, 2.f));
      },
      arg("luma"), arg("mask") = pyb::none(), arg("sigma") = MachBandOptions{}.sigma,
      arg("threshold") = MachBandOptions{}.threshold,
      "The Mach band pixels of an sRGB luma image (srgb_luma) within `mask` (None = everywhere) eroded by\n"
      "ceil(3 sigma) + 1 px (docs/method.md 'The Mach band metric'; sigma in pixels, threshold T on |L(p) - L(q)|).");
  m.def(
      "compare_mach_bands",
      [](const MachBands& render, const MachBands& truth, float match_radius) {
        if (render.bands.size() != truth.bands.size()) raise("compare_mach_bands: the two differ in size");
        return comparison_dict(compare_mach_bands(render, truth, mach_options(1.5f, 0.02f, match_radius)));
      },
      arg("render"), arg("truth"), arg("match_radius") = MachBandOptions{}.match_radius,
      "A render's Mach bands against the truth's: mach_bands, truth_mach_bands, spurious (render bands with no\n"
      "truth band within match_radius px, Chebyshev), missing, precision, recall, mach_f1, edge_fidelity.");
  m.def(
      "spurious_mach_bands_in",
      [](const MachBands& render, const MachBands& truth, const pyb::handle& region, float match_radius) {
        if (render.bands.size() != truth.bands.size()) raise("spurious_mach_bands_in: the two differ in size");
        const std::vector<uint8_t> r = to_mask(region, render.response.width, render.response.height, "region");
        return spurious_mach_bands_in(render, truth, r, mach_options(1.5f, 0.02f, match_radius));
      },
      arg("render"), arg("truth"), arg("region"), arg("match_radius") = MachBandOptions{}.match_radius,
      "The render's spurious Mach band pixels inside `region` (H, W).");
  m.def(
      "psnr",
      [](const pyb::handle& a, const pyb::handle& b, const pyb::handle& mask) {
        const Image x = to_image(a, 0, "a"), y = to_image(b, 0, "b");
        same_size(x, y, "psnr");
        return psnr(x, y, to_mask(mask, x.width, x.height, "mask"));
      },
      arg("a"), arg("b"), arg("mask") = pyb::none(),
      "PSNR (dB) of two linear images on sRGB-encoded RGB in [0, 1] over `mask`: inf for identical images, nan\n"
      "for an empty mask.");
  m.def(
      "ssim",
      [](const pyb::handle& a, const pyb::handle& b, const pyb::handle& mask) {
        const Image x = to_image(a, 1, "luma_a"), y = to_image(b, 1, "luma_b");
        same_size(x, y, "ssim");
        return ssim(x, y, to_mask(mask, x.width, x.height, "mask"));
      },
      arg("luma_a"), arg("luma_b"), arg("mask") = pyb::none(),
      "Mean SSIM (Wang et al. 2004; 11x11 Gaussian window sigma 1.5, K1 0.01, K2 0.03) of two sRGB luma images\n"
      "over `mask` (pass the eroded mask, as the harness does).");
  m.def(
      "measure_frame",
      [](const pyb::handle& render, const pyb::handle& truth, const pyb::handle& mask) {
        Image r = to_image(render, 3, "render"), t = to_image(truth, 3, "truth");
        same_size(r, t, "measure_frame");
        const TruthFrame prepared = prepare_truth_frame(t, to_mask(mask, t.width, t.height, "mask"));
        return frame_dict(measure_frame(r, prepared));
      },
      arg("render"), arg("truth"), arg("mask") = pyb::none(),
      "Everything the harness measures per frame, render (H, W, 3) against truth (linear RGB) in `mask` (the\n"
      "frame's coverage): the compare_mach_bands keys plus psnr and ssim.");
  m.def("percentile", &percentile, arg("values"), arg("p"), "numpy's default (linear) percentile, p in [0, 100].");
}

// machtex.PoppingMeter.
void bind_popping_meter(pyb::module_& m) {
  struct PyPoppingMeter {
    PoppingMeter meter;
    size_t texels = 0;
  };
  pyb::class_<PyPoppingMeter>(m, "PoppingMeter",
                              "Popping in texture space (docs/method.md 'The Mach band metric'): per consecutive pair of views, the\n"
                              "fraction of texels seen in both whose sRGB luma changes by more than `threshold`.")
      .def(pyb::init([](float threshold) {
             if (!(threshold >= 0.f) || !std::isfinite(threshold)) raise("threshold must be a finite number >= 0");
             PoppingOptions o;
             o.threshold = threshold;
             return PyPoppingMeter{PoppingMeter(o), 0};
           }),
           arg("threshold") = PoppingOptions{}.threshold)
      .def(
          "add_view",
          [](PyPoppingMeter& p, const pyb::handle& luma, const pyb::handle& seen) {
            auto l = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(luma);
            if (!l) raise("luma: expected an array of numbers");
            const size_t n = size_t(l.size());
            if (p.texels && n != p.texels)
              raise("luma: " + std::to_string(n) + " texels, but the first view had " + std::to_string(p.texels));
            std::vector<uint8_t> s;
            if (!seen.is_none()) {
              auto a = pyb::array_t<uint8_t, pyb::array::c_style | pyb::array::forcecast>::ensure(
                  pyb::module_::import("numpy").attr("not_equal")(seen, 0));
              if (!a || size_t(a.size()) != n) raise("seen: expected as many values as luma");
              s.assign(a.data(), a.data() + n);
            }
            p.texels = n;
            p.meter.add_view(std::vector<float>(l.data(), l.data() + n), s);
          },
          arg("luma"), arg("seen") = pyb::none(),
          "Adds a view: its per-texel sRGB luma (any shape, e.g. ViewTexture.luma()) and where some camera sees\n"
          "it (None = everywhere; ViewTexture.seen()).")
      .def("result", [](const PyPoppingMeter& p) { return popping_dict(p.meter.result()); },
           "{fractions: one per pair, percentile_95: the reported figure, mean}")
      .def("reset", [](PyPoppingMeter& p) {
        p.meter.reset();
        p.texels = 0;
      });
}

void bind_metrics(pyb::module_& m) {
  bind_mach_bands(m);
  bind_metric_functions(m);
  bind_popping_meter(m);
}

struct PyCapture {
  Capture capture;
};

pyb::list images_list(const pyb::object& self, std::vector<Image>& images) {
  pyb::list out;
  for (Image& img : images) out.append(view_of(img.pixels.data(), {img.height, img.width, img.channels}, self));
  return out;
}

void bind_capture(pyb::module_& m) {
  pyb::class_<PyCapture>(m, "Capture",
                         "A synthetic capture of a built-in scene (bake/synth/capture.h), held in memory: photographs and\n"
                         "ground-truth frames as read-only (H, W, 3) float32 linear-light views, their cameras, the proxy.")
      .def_property_readonly("scene", [](const PyCapture& c) { return c.capture.scene.name; })
      .def_property_readonly("photos", [](const pyb::object& self) {
        return images_list(self, self.cast<PyCapture&>().capture.photos);
      }, "list of (H, W, 3) float32: the photographs, linear light")
      .def_property_readonly("photo_cameras", [](const PyCapture& c) { return c.capture.photo_cameras; })
      .def_property_readonly("photo_sun_scales", [](const PyCapture& c) { return c.capture.photo_sun_scales; })
      .def_property_readonly("path_cameras", [](const PyCapture& c) { return c.capture.path_cameras; },
                             "the novel path's cameras")
      .def_property_readonly("path_frames", [](const pyb::object& self) {
        return images_list(self, self.cast<PyCapture&>().capture.path_frames);
      }, "list of (H, W, 3) float32: the path's ground truth, linear light")
      .def_property_readonly("proxy_positions", [](const pyb::object& self) {
        const Mesh& p = self.cast<PyCapture&>().capture.scene.proxy;
        return view_of(reinterpret_cast<const float*>(p.positions.data()), {pyb::ssize_t(p.positions.size()), 3}, self);
      }, "(vertices, 3) float32: the proxy plane, metres")
      .def_property_readonly("proxy_indices", [](const pyb::object& self) {
        const Mesh& p = self.cast<PyCapture&>().capture.scene.proxy;
        return view_of(p.indices.data(), {pyb::ssize_t(p.indices.size() / 3), 3}, self);
      })
      .def_property_readonly("seconds", [](const PyCapture& c) { return c.capture.seconds; })
      .def("write", [](const PyCapture& c, const std::string& dir) { check(write_capture(c.capture, dir)); }, arg("dir"),
           "Writes the capture's files (cameras.json, photos/, path/, proxy.obj, scene.json) into `dir`.");

  m.def(
      "capture",
      [](const std::string& scene, int photos, int frames, std::pair<int, int> photo_size, std::pair<int, int> frame_size,
         int spp) {
        CaptureOptions o;
        if (!parse_scene_kind(scene, &o.scene))
          raise("scene must be one of " + std::string(scene_kind_names()) + ", not '" + scene + "'");
        o.photo_count = photos;
        o.frame_count = frames;
        o.photo_width = photo_size.first;
        o.photo_height = photo_size.second;
        o.frame_width = frame_size.first;
        o.frame_height = frame_size.second;
        o.samples_per_pixel = spp;
        check(validate(o));
        return PyCapture{take(capture_scene(o, interrupted_progress))};
      },
      arg("scene") = "facade", arg("photos") = CaptureOptions{}.photo_count, arg("frames") = CaptureOptions{}.frame_count,
      arg("photo_size") = std::pair<int, int>(CaptureOptions{}.photo_width, CaptureOptions{}.photo_height),
      arg("frame_size") = std::pair<int, int>(CaptureOptions{}.frame_width, CaptureOptions{}.frame_height),
      arg("spp") = CaptureOptions{}.samples_per_pixel,
      "Renders a built-in scene (facade, facade-brick, flat, facade-levels, facade-specular, facade-light) with\n"
      "Embree from its true geometry: `photos` photographs on a street-level arc and `frames` ground-truth\n"
      "frames along a novel path (sizes (width, height) in pixels, spp samples per pixel). docs/capture.md 'Capture'.");
  m.def(
      "bake",
      [](const PyCapture& c, const std::string& path, float texel_size, bool equalize_exposure, const std::string& encoding,
         bool relief) {
        PipelineOptions po;
        po.relief.enabled = relief;
        if (!(texel_size >= 0.f) || !std::isfinite(texel_size)) raise("texel_size must be a finite number >= 0 (0 = derive)");
        po.texel_size = texel_size;
        po.equalize_exposure = equalize_exposure;
        if (!parse_sample_encoding(encoding, &po.bake.encoding))
          raise("encoding must be srgb8 or half, not '" + encoding + "'");
        PipelineReport report;
        AssetData data = take(bake_proxy_in_memory(c.capture.scene.proxy, c.capture.photo_cameras, c.capture.photos, po,
                                                   interrupted_progress, &report));
        check(write_asset(path, data));
        return take(Asset::read(path));
      },
      arg("capture"), arg("path"), arg("texel_size") = 0.f, arg("equalize_exposure") = true, arg("encoding") = "srgb8",
      arg("relief") = false,
      "Bakes a capture's photographs onto its proxy as `machtex bake` would (texel size in metres, 0 = derived\n"
      "from the photos), writes the asset to `path` and returns it, read back. relief=True: `--relief auto` (heights\n"
      "from the photos where the self-check keeps them; asset.heights, asset.bake_options 'relief.*').");
}

pyb::dict figures_dict(const PathFigures& f) {
  pyb::dict d;
  d["mode"] = f.mode;
  d["weights"] = f.weights;
  d["k"] = f.k;
  d["fdi_width"] = double(f.fdi_width);
  d["seams"] = f.seams;
  d["t_n_cameras"] = f.t_n_cameras;
  d["temporal"] = f.temporal;
  d["transition_spurious_mean"] = f.transition_spurious_mean();
  d["mach_bands_mean"] = f.mach_bands_mean();
  d["spurious_mach_bands_mean"] = f.spurious_mach_bands_mean();
  d["missing_mach_bands_mean"] = f.missing_mach_bands_mean();
  d["mach_f1_mean"] = f.mach_f1_mean();
  d["edge_fidelity_mean"] = f.edge_fidelity_mean();
  d["psnr_mean"] = f.psnr_mean();
  d["ssim_mean"] = f.ssim_mean();
  d["popping"] = f.popping.percentile_95;
  d["popping_mean"] = f.popping.mean;
  pyb::dict per_frame;
  per_frame["mach_bands"] = f.mach_bands;
  per_frame["spurious"] = f.spurious;
  per_frame["mach_f1"] = f.mach_f1;
  per_frame["transition_spurious"] = f.transition_spurious;
  per_frame["psnr"] = f.psnr;
  per_frame["ssim"] = f.ssim;
  per_frame["popping"] = f.popping.fractions;
  d["per_frame"] = per_frame;
  return d;
}

struct PyExperiment {
  pyb::object asset, strategy;
  std::unique_ptr<PathExperiment> run;
  std::unique_ptr<PathScratch> scratch;
};

// The ground truth of frame i: truth_frames[i], or the camera's image file.
Image truth_of(const pyb::object& truth_frames, size_t i, const Camera& camera) {
  if (truth_frames.is_none()) {
    if (camera.image.empty()) raise("experiment: camera " + camera.name + " names no ground-truth image; pass truth_frames");
    return take(read_image_linear(camera.image, 3));
  }
  const pyb::object frame = truth_frames[pyb::int_(i)];
  return to_image(frame, 3, ("truth_frames[" + std::to_string(i) + "]").c_str());
}

void bind_experiment(pyb::module_& m) {
  pyb::class_<PyExperiment>(m, "Experiment",
                            "One configuration played along a camera path against ground truth (bake/eval/experiment.h), frame by\n"
                            "frame: play(camera, truth) per frame, figures() at the end. experiment() runs a whole path.")
      .def(pyb::init([](const pyb::object& asset, PlaybackOptions options, const pyb::object& strategy, bool transition) {
             validate(options);
             std::shared_ptr<TmStrategy> s = strategy_from(strategy, &options);
             ExperimentOptions xo;
             xo.transition = transition;
             PyExperiment e{asset, strategy, nullptr, std::make_unique<PathScratch>()};
             const AssetView& a = asset.cast<const Asset&>().view();
             {
               CallScope scope(pyb::none(), asset);
               e.run = s ? std::make_unique<PathExperiment>(a, options, s, xo) : std::make_unique<PathExperiment>(a, options, xo);
             }
             check(e.run->playback().status());
             return e;
           }),
           arg("asset"), arg("options") = PlaybackOptions{}, arg("strategy") = pyb::none(), arg("transition") = true)
      .def(
          "play",
          [](const pyb::object& self, const Camera& camera, const pyb::handle& truth) {
            PyExperiment& e = self.cast<PyExperiment&>();
            check(validate(camera));
            const Image t = to_image(truth, 3, "truth");
            CallScope scope(self, e.asset);
            e.scratch->next_frame();
            return frame_dict(take(e.run->play(camera, t, e.scratch.get())));
          },
          arg("camera"), arg("truth"),
          "Renders the next view and measures it against `truth` (H, W, 3 linear RGB at the camera's size);\n"
          "returns that frame's figures (measure_frame's keys).")
      .def("figures", [](const PyExperiment& e) { return figures_dict(e.run->figures()); },
           "The figures so far under the demo's keys (report.json path.modes.<mode>).")
      .def_property_readonly("frames", [](const PyExperiment& e) { return e.run->frames(); })
      .def_property_readonly("mode_name", [](const PyExperiment& e) { return e.run->playback().mode_name(); })
      .def_property_readonly("frame", [](const PyExperiment& e) { return e.run->frame(); }, "the last frame (a copy)")
      .def_property_readonly("texture", [](const PyExperiment& e) { return e.run->texture(); }, "the last view texture (a copy)")
      .def_property_readonly("timings", [](const PyExperiment& e) {
        const PlaybackTimings& t = e.run->playback().timings();
        pyb::dict d;
        d["blend_ms"] = t.blends ? 1e3 * t.blend_seconds / t.blends : 0.0;
        d["render_ms"] = t.renders ? 1e3 * t.render_seconds / t.renders : 0.0;
        d["blends"] = t.blends;
        return d;
      }, "the playback's blend_ms (strategy included) and render_ms per view");

  m.def(
      "experiment",
      [](const pyb::object& asset, const pyb::object& cameras_obj, const pyb::object& truth_frames, const pyb::object& strategy,
         const std::string& mode, const pyb::object& options_obj, bool transition) {
        PlaybackOptions options = options_obj.is_none() ? PlaybackOptions{} : options_obj.cast<PlaybackOptions>();
        options.blend.mode = parse_mode(mode);
        std::vector<Camera> cameras;
        if (pyb::isinstance<pyb::str>(cameras_obj)) cameras = take(read_camera_json(cameras_obj.cast<std::string>())).cameras;
        else cameras = cameras_obj.cast<std::vector<Camera>>();
        if (!truth_frames.is_none() && size_t(pyb::len(truth_frames)) != cameras.size())
          raise("experiment: " + std::to_string(cameras.size()) + " camera(s) but " +
                std::to_string(pyb::len(truth_frames)) + " ground-truth frame(s)");
        for (const Camera& c : cameras) check(validate(c));
        // The Experiment object owns what a Python strategy is shown.
        pyb::object e = pyb::module_::import("machtex").attr("Experiment")(asset, options, strategy, transition);
        PyExperiment& x = e.cast<PyExperiment&>();
        for (size_t i = 0; i < cameras.size(); ++i) {
          const Image truth = truth_of(truth_frames, i, cameras[i]);
          CallScope scope(e, asset);
          x.scratch->next_frame();
          take(x.run->play(cameras[i], truth, x.scratch.get()));
          if (PyErr_CheckSignals() != 0) throw pyb::error_already_set();
        }
        return figures_dict(x.run->figures());
      },
      arg("asset"), arg("cameras"), arg("truth_frames") = pyb::none(), arg("strategy") = pyb::none(), arg("mode") = "fdi",
      arg("options") = pyb::none(), arg("transition") = true,
      "Plays `cameras` (a list of Camera, or a camera file whose images are the ground truth) through a\n"
      "Playback of `asset` and measures every frame against its ground truth (truth_frames: a sequence of\n"
      "(H, W, 3) linear images, or None to read each camera's image), exactly as the demo measures its\n"
      "path. strategy: None (options.seams), 'smooth', 'cut', a SeamOptions, or a machtex.SeamStrategy\n"
      "(mode must then be fdi). Returns the demo's path.modes.<mode> figures: mode, weights, k, fdi_width,\n"
      "seams, t_n_cameras, temporal, mach_bands_mean, spurious_mach_bands_mean, missing_mach_bands_mean,\n"
      "mach_f1_mean, edge_fidelity_mean, psnr_mean, ssim_mean, popping (95th percentile), popping_mean,\n"
      "transition_spurious_mean (spurious bands within 4 px of a t_m transition line; with transition=True)\n"
      "and per_frame lists. A built-in and a Python strategy are measured by the same code.");
}

}  // namespace

void bind_eval(pyb::module_& m) {
  bind_metrics(m);
  bind_capture(m);
  bind_experiment(m);
}

}  // namespace machtex::py
