// Options, the view texture, blend_view / blend_t_n, the seam-aware filters, the rasteriser and
// the hole fill.

#include <cmath>
#include <cstring>

#include "py_bind_types.h"
#include "py_common.h"
#include "runtime/blend.h"
#include "runtime/relief.h"
#include "runtime/hole_fill.h"
#include "runtime/playback.h"
#include "runtime/rasterizer.h"
#include "runtime/seam_filter.h"
#include "runtime/seams.h"

namespace machtex::py {

using pyb::arg;

glm::vec3 to_vec3(const pyb::handle& obj, const char* what) {
  auto a = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(obj);
  if (!a || a.size() != 3) raise(std::string(what) + ": expected 3 numbers");
  const glm::vec3 v(a.at(0), a.at(1), a.at(2));
  if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) raise(std::string(what) + ": must be finite");
  return v;
}
pyb::array from_vec3(const glm::vec3& v) {
  pyb::array_t<float> a(3);
  for (int i = 0; i < 3; ++i) a.mutable_at(i) = v[i];
  return a;
}

void check_texture(const AssetView& a, const ViewTexture& t, const char* what) {
  if (t.width != int(a.atlas_width) || t.height != int(a.atlas_height))
    raise(std::string(what) + ": a " + std::to_string(t.width) + "x" + std::to_string(t.height) +
          " texture, but the asset's atlas is " + std::to_string(a.atlas_width) + "x" + std::to_string(a.atlas_height));
}

pyb::array candidates_array(std::vector<TmCandidate>&& candidates) {
  auto* owned = new std::vector<TmCandidate>(std::move(candidates));
  pyb::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<TmCandidate>*>(p); });
  return pyb::array(candidate_dtype(), {pyb::ssize_t(owned->size())}, {pyb::ssize_t(sizeof(TmCandidate))},
                    owned->data(), free_it);
}

void validate(const BlendOptions& o) {
  if (o.k < 1 || o.k > kMaxBlendCameras)
    raise("k must be between 1 and " + std::to_string(kMaxBlendCameras) + ", not " + std::to_string(o.k));
  if (!(o.fdi_width >= 0.f) || !std::isfinite(o.fdi_width)) raise("fdi_width must be a finite number >= 0");
  if (!(o.ulr_epsilon > 0.f) || !std::isfinite(o.ulr_epsilon)) raise("ulr_epsilon must be a finite number > 0");
}
void validate(const SeamOptions& s) {
  if (!(s.radius >= 0.f) || !(s.radius <= 16.f)) raise("seam radius must be between 0 and 16 texels");
  if (s.t_n_cameras < 0 || s.t_n_cameras > kMaxBlendCameras)
    raise("t_n_cameras must be between 0 and " + std::to_string(kMaxBlendCameras));
  if (!(s.edge_threshold >= 0.f) || !std::isfinite(s.edge_threshold)) raise("edge_threshold must be a number >= 0");
  if (s.cut_tile < 1) raise("cut_tile must be >= 1");
}
void validate(const TemporalOptions& t) {
  if (!(t.hysteresis >= 0.f) || !std::isfinite(t.hysteresis)) raise("hysteresis must be a number >= 0");
  if (t.fade_views < 1 || t.fade_views > 255) raise("fade_views must be between 1 and 255");
}
void validate_relief(const ReliefOptions& o) {
  if (o.max_steps < 1 || o.max_steps > 1024) raise("relief max_steps must be 1 to 1024");
  if (o.refine_steps < 0 || o.refine_steps > 16) raise("relief refine_steps must be 0 to 16");
  if (!(o.min_cos > 0.f && o.min_cos <= 1.f)) raise("relief min_cos must be in (0, 1]");
  if (!std::isfinite(o.fade_start) || !std::isfinite(o.fade_end) || o.fade_start < 0.f ||
      (o.fade_end > 0.f && o.fade_end <= o.fade_start))
    raise("relief fade_start must be >= 0 degrees and fade_end above it (or <= 0: no turn)");
}

void validate(const PlaybackOptions& o) {
  validate_relief(o.relief);
  validate(o.blend);
  validate(o.seams);
  validate(o.temporal);
  if (!(o.render.near_plane > 0.f) || !std::isfinite(o.render.near_plane)) raise("near_plane must be a finite number > 0");
  if (o.seams.strategy != SeamStrategy::none && o.blend.mode != BlendMode::fdi)
    raise(std::string("seams ") + to_string(o.seams.strategy) + " needs mode fdi (a strategy chooses fdi's t_m), not " +
          to_string(o.blend.mode));
}

BlendMode parse_mode(const std::string& s) {
  BlendMode m;
  if (!parse_blend_mode(s, &m)) raise("mode must be one of " + blend_mode_names() + ", not '" + s + "'");
  return m;
}
SeamStrategy parse_strategy(const std::string& s) {
  SeamStrategy v;
  if (!parse_seam_strategy(s, &v)) raise("seams must be one of " + seam_strategy_names() + ", not '" + s + "'");
  return v;
}
SeamOptions seam_options(const std::string& strategy, int t_n_cameras, float radius, float edge_threshold,
                         int cut_tile) {
  SeamOptions s;
  s.strategy = parse_strategy(strategy);
  s.t_n_cameras = t_n_cameras;
  s.radius = radius;
  s.edge_threshold = edge_threshold;
  s.cut_tile = cut_tile;
  validate(s);
  return s;
}

namespace {

Weighting parse_weights(const std::string& s) {
  Weighting w;
  if (!parse_weighting(s, &w)) raise("weighting must be ulr or angular, not '" + s + "'");
  return w;
}
HoleMode parse_holes(const std::string& s) {
  HoleMode h;
  if (!parse_hole_mode(s, &h)) raise("holes must be fill or flag, not '" + s + "'");
  return h;
}

// machtex.BlendOptions.
void bind_blend_options(pyb::module_& m) {
  pyb::class_<BlendOptions>(m, "BlendOptions",
                            "The per-view blend (runtime/blend.h, docs/method.md 'Blending'): mode nearest | linear | fdi | fdi-paper;\n"
                            "weighting ulr | angular; k cameras per texel (1..16); fdi_width W in normalised weight.")
      .def(pyb::init([](const std::string& mode, const std::string& weighting, int k, float fdi_width, float ulr_epsilon) {
             BlendOptions o;
             o.mode = parse_mode(mode);
             o.weighting = parse_weights(weighting);
             o.k = k;
             o.fdi_width = fdi_width;
             o.ulr_epsilon = ulr_epsilon;
             validate(o);
             return o;
           }),
           arg("mode") = "fdi", arg("weighting") = "ulr", arg("k") = BlendOptions{}.k,
           arg("fdi_width") = BlendOptions{}.fdi_width, arg("ulr_epsilon") = BlendOptions{}.ulr_epsilon)
      .def_property("mode", [](const BlendOptions& o) { return std::string(to_string(o.mode)); },
                    [](BlendOptions& o, const std::string& s) { o.mode = parse_mode(s); })
      .def_property("weighting", [](const BlendOptions& o) { return std::string(to_string(o.weighting)); },
                    [](BlendOptions& o, const std::string& s) { o.weighting = parse_weights(s); })
      .def_readwrite("k", &BlendOptions::k, "cameras blended per texel (1..16)")
      .def_readwrite("fdi_width", &BlendOptions::fdi_width, "W, normalised weight; 0 = t_m from the best camera only")
      .def_readwrite("ulr_epsilon", &BlendOptions::ulr_epsilon)
      .def("__repr__", [](const BlendOptions& o) {
        return std::string("BlendOptions(mode='") + to_string(o.mode) + "', weighting='" + to_string(o.weighting) +
               "', k=" + std::to_string(o.k) + ", fdi_width=" + std::to_string(o.fdi_width) + ")";
      });

}

// machtex.SeamOptions and TemporalOptions.
void bind_seam_options(pyb::module_& m) {
  pyb::class_<SeamOptions>(m, "SeamOptions",
                           "A built-in seam strategy's options (runtime/seams.h): strategy none | smooth | cut; t_n_cameras\n"
                           "(t_n blended over them, 0 = the blend's k); radius of the spatial t_m cross-fade (texels);\n"
                           "cut's edge_threshold (sRGB luma step of t_m) and cut_tile (texels).")
      .def(pyb::init(&seam_options),
           arg("strategy") = "none", arg("t_n_cameras") = SeamOptions{}.t_n_cameras, arg("radius") = SeamOptions{}.radius,
           arg("edge_threshold") = SeamOptions{}.edge_threshold, arg("cut_tile") = SeamOptions{}.cut_tile)
      .def_property("strategy", [](const SeamOptions& o) { return std::string(to_string(o.strategy)); },
                    [](SeamOptions& o, const std::string& s) { o.strategy = parse_strategy(s); })
      .def_readwrite("t_n_cameras", &SeamOptions::t_n_cameras)
      .def_readwrite("radius", &SeamOptions::radius, "texels")
      .def_readwrite("edge_threshold", &SeamOptions::edge_threshold)
      .def_readwrite("cut_tile", &SeamOptions::cut_tile, "texels")
      .def("__repr__", [](const SeamOptions& o) {
        return std::string("SeamOptions(strategy='") + to_string(o.strategy) + "', t_n_cameras=" +
               std::to_string(o.t_n_cameras) + ", radius=" + std::to_string(o.radius) + ")";
      });

  pyb::class_<TemporalOptions>(m, "TemporalOptions",
                               "Temporal coherence of a seam strategy in the playback object: hysteresis (normalised weight a\n"
                               "new t_m camera must win by), fade_views (views a change is cross-faded over, 1..255).")
      .def(pyb::init([](bool enabled, float hysteresis, int fade_views) {
             TemporalOptions t;
             t.enabled = enabled;
             t.hysteresis = hysteresis;
             t.fade_views = fade_views;
             validate(t);
             return t;
           }),
           arg("enabled") = true, arg("hysteresis") = TemporalOptions{}.hysteresis,
           arg("fade_views") = TemporalOptions{}.fade_views)
      .def_readwrite("enabled", &TemporalOptions::enabled)
      .def_readwrite("hysteresis", &TemporalOptions::hysteresis)
      .def_readwrite("fade_views", &TemporalOptions::fade_views)
      .def("__repr__", [](const TemporalOptions& t) {
        return std::string("TemporalOptions(enabled=") + (t.enabled ? "True" : "False") +
               ", hysteresis=" + std::to_string(t.hysteresis) + ", fade_views=" + std::to_string(t.fade_views) + ")";
      });

}

// machtex.RenderOptions and ReliefOptions.
void bind_render_options(pyb::module_& m) {
  pyb::class_<RenderOptions>(m, "RenderOptions",
                             "The rasteriser's options: background and unseen_colour (linear RGB), near_plane (metres),\n"
                             "volume_reach (voxel sizes; volume assets: how far a pixel off the voxels reaches).")
      .def(pyb::init([](const pyb::handle& background, const pyb::handle& unseen, float near_plane, float volume_reach) {
             RenderOptions r;
             r.background = to_vec3(background, "background");
             r.unseen_colour = to_vec3(unseen, "unseen_colour");
             r.near_plane = near_plane;
             r.volume_reach = volume_reach;
             if (!(near_plane > 0.f) || !std::isfinite(near_plane)) raise("near_plane must be a finite number > 0");
             if (!(volume_reach >= 0.f) || !std::isfinite(volume_reach)) raise("volume_reach must be a finite number >= 0");
             return r;
           }),
           arg("background") = std::vector<float>{0, 0, 0}, arg("unseen_colour") = std::vector<float>{1, 0, 1},
           arg("near_plane") = RenderOptions{}.near_plane, arg("volume_reach") = RenderOptions{}.volume_reach)
      .def_property("background", [](const RenderOptions& r) { return from_vec3(r.background); },
                    [](RenderOptions& r, const pyb::handle& v) { r.background = to_vec3(v, "background"); })
      .def_property("unseen_colour", [](const RenderOptions& r) { return from_vec3(r.unseen_colour); },
                    [](RenderOptions& r, const pyb::handle& v) { r.unseen_colour = to_vec3(v, "unseen_colour"); })
      .def_readwrite("near_plane", &RenderOptions::near_plane)
      .def_readwrite("volume_reach", &RenderOptions::volume_reach,
                     "volume assets: voxel sizes a pixel off the baked voxels reaches for the nearest seen one");

  pyb::class_<ReliefOptions>(m, "ReliefOptions",
                             "The parallax march over an asset's heights (runtime/relief.h): enabled (march when the asset\n"
                             "has heights), max_steps, refine_steps, min_cos, and the turn toward the cameras' directions\n"
                             "between fade_start and fade_end degrees from the nearest camera (fade_end <= 0: none).")
      .def(pyb::init([](bool enabled, int max_steps, int refine_steps, float min_cos, float fade_start, float fade_end) {
             ReliefOptions o;
             o.enabled = enabled;
             o.max_steps = max_steps;
             o.refine_steps = refine_steps;
             o.min_cos = min_cos;
             o.fade_start = fade_start;
             o.fade_end = fade_end;
             validate_relief(o);
             return o;
           }),
           arg("enabled") = ReliefOptions{}.enabled, arg("max_steps") = ReliefOptions{}.max_steps,
           arg("refine_steps") = ReliefOptions{}.refine_steps, arg("min_cos") = ReliefOptions{}.min_cos,
           arg("fade_start") = ReliefOptions{}.fade_start, arg("fade_end") = ReliefOptions{}.fade_end)
      .def_readwrite("enabled", &ReliefOptions::enabled)
      .def_readwrite("max_steps", &ReliefOptions::max_steps, "linear steps along a ray's footprint, at most")
      .def_readwrite("refine_steps", &ReliefOptions::refine_steps, "bisection steps after the first step below")
      .def_readwrite("min_cos", &ReliefOptions::min_cos, "the view ray's |cos| to the normal is clamped to this")
      .def_readwrite("fade_start", &ReliefOptions::fade_start, "degrees: the viewer's own direction within")
      .def_readwrite("fade_end", &ReliefOptions::fade_end, "degrees: the cameras' directions beyond (<= 0: no turn)");

}

// machtex.PlaybackOptions, over the others.
void bind_playback_options(pyb::module_& m) {
  pyb::class_<PlaybackOptions>(m, "PlaybackOptions",
                               "Everything the playback object does per view: blend (BlendOptions), seams (SeamOptions: a\n"
                               "built-in strategy), temporal (TemporalOptions), holes 'fill' | 'flag', render (RenderOptions;\n"
                               "its unseen_colour is also the blend's), relief (ReliefOptions: the parallax march over an\n"
                               "asset's heights).")
      .def(pyb::init([](const BlendOptions& blend, const SeamOptions& seams, const TemporalOptions& temporal,
                        const std::string& holes, const RenderOptions& render, const ReliefOptions& relief) {
             PlaybackOptions o;
             o.blend = blend;
             o.seams = seams;
             o.temporal = temporal;
             o.holes = parse_holes(holes);
             o.render = render;
             o.relief = relief;
             validate(o);
             return o;
           }),
           arg("blend") = BlendOptions{}, arg("seams") = SeamOptions{}, arg("temporal") = TemporalOptions{},
           arg("holes") = "fill", arg("render") = RenderOptions{}, arg("relief") = ReliefOptions{})
      .def_readwrite("relief", &PlaybackOptions::relief)
      .def_readwrite("blend", &PlaybackOptions::blend)
      .def_readwrite("seams", &PlaybackOptions::seams)
      .def_readwrite("temporal", &PlaybackOptions::temporal)
      .def_property("holes", [](const PlaybackOptions& o) { return std::string(to_string(o.holes)); },
                    [](PlaybackOptions& o, const std::string& s) { o.holes = parse_holes(s); })
      .def_readwrite("render", &PlaybackOptions::render)
      .def_property_readonly("mode_name", [](const PlaybackOptions& o) { return mode_name(o); },
                             "'fdi', 'fdi+smooth', ... as reports name it");
}

void bind_options(pyb::module_& m) {
  bind_blend_options(m);
  bind_seam_options(m);
  bind_render_options(m);
  bind_playback_options(m);
}

void bind_texture(pyb::module_& m) {
  pyb::class_<ViewTexture> t(m, "ViewTexture",
                             "A view's atlas texture (runtime/blend.h). rgb (H, W, 3) float32 linear light; state (H, W) uint8\n"
                             "(EMPTY off the proxy, SEEN blended, UNSEEN no camera, GUTTER_SEEN / GUTTER_UNSEEN a gutter texel\n"
                             "repeating a chart texel, FILLED a hole filled from its neighbourhood, GUTTER_FILLED); t_m_camera\n"
                             "(H, W) uint16, the camera t_m mostly comes from (0xffff none). The arrays are writable views of\n"
                             "this object's own buffers (this texture is yours: a copy of the runtime's).");
  t.attr("EMPTY") = int(ViewTexture::kEmpty);
  t.attr("SEEN") = int(ViewTexture::kSeen);
  t.attr("UNSEEN") = int(ViewTexture::kUnseen);
  t.attr("GUTTER_SEEN") = int(ViewTexture::kGutterSeen);
  t.attr("GUTTER_UNSEEN") = int(ViewTexture::kGutterUnseen);
  t.attr("FILLED") = int(ViewTexture::kFilled);
  t.attr("GUTTER_FILLED") = int(ViewTexture::kGutterFilled);
  m.attr("NO_CAMERA") = int(kNoCamera);
  m.attr("NO_SAMPLE") = uint32_t(kNoSample);
  m.attr("CANDIDATE_DTYPE") = candidate_dtype();
  t.def(pyb::init([](const pyb::handle& rgb, const pyb::handle& state, const pyb::handle& t_m_camera) {
          Image img = to_image(rgb, 3, "rgb");
          ViewTexture v;
          v.width = img.width;
          v.height = img.height;
          v.rgb = std::move(img.pixels);
          const size_t n = size_t(v.width) * v.height;
          if (state.is_none()) {
            v.state.assign(n, ViewTexture::kSeen);
          } else {
            auto s = pyb::array_t<uint8_t, pyb::array::c_style | pyb::array::forcecast>::ensure(state);
            if (!s || s.ndim() != 2 || s.shape(0) != v.height || s.shape(1) != v.width)
              raise("state: expected (" + std::to_string(v.height) + ", " + std::to_string(v.width) + ") uint8");
            v.state.assign(s.data(), s.data() + n);
            for (uint8_t x : v.state)
              if (x > ViewTexture::kGutterFilled) raise("state: " + std::to_string(x) + " is not a texel state (0..6)");
          }
          if (t_m_camera.is_none()) {
            v.t_m_camera.assign(n, kNoCamera);
          } else {
            auto c = pyb::array_t<uint16_t, pyb::array::c_style | pyb::array::forcecast>::ensure(t_m_camera);
            if (!c || c.ndim() != 2 || c.shape(0) != v.height || c.shape(1) != v.width)
              raise("t_m_camera: expected (" + std::to_string(v.height) + ", " + std::to_string(v.width) + ") uint16");
            v.t_m_camera.assign(c.data(), c.data() + n);
          }
          return v;
        }),
        arg("rgb"), arg("state") = pyb::none(), arg("t_m_camera") = pyb::none(),
        "A texture from arrays (copied): rgb (H, W, 3); state defaults to SEEN everywhere.")
      .def_readonly("width", &ViewTexture::width)
      .def_readonly("height", &ViewTexture::height)
      .def_property_readonly("rgb", [](const pyb::object& self) {
        ViewTexture& v = self.cast<ViewTexture&>();
        return view_of(v.rgb.data(), {v.height, v.width, 3}, self, true);
      }, "(H, W, 3) float32, linear light")
      .def_property_readonly("state", [](const pyb::object& self) {
        ViewTexture& v = self.cast<ViewTexture&>();
        return view_of(v.state.data(), {v.height, v.width}, self, true);
      }, "(H, W) uint8 texel states (class constants)")
      .def_property_readonly("t_m_camera", [](const pyb::object& self) {
        ViewTexture& v = self.cast<ViewTexture&>();
        return view_of(v.t_m_camera.data(), {v.height, v.width}, self, true);
      }, "(H, W) uint16, NO_CAMERA where none")
      .def("seen", [](const ViewTexture& v) {
        std::vector<uint8_t> s(v.state.size());
        for (size_t i = 0; i < s.size(); ++i) s[i] = v.state[i] == ViewTexture::kSeen;
        return from_mask(std::move(s), v.width, v.height);
      }, "(H, W) bool: texels some camera sees (what the metrics count)")
      .def("luma", [](const ViewTexture& v) {
        std::vector<float> l(size_t(v.width) * v.height);
        for (size_t i = 0; i < l.size(); ++i)
          l[i] = luma709(linear_to_srgb_fast(v.rgb[3 * i]), linear_to_srgb_fast(v.rgb[3 * i + 1]),
                         linear_to_srgb_fast(v.rgb[3 * i + 2]));
        return adopt(std::move(l), {v.height, v.width});
      }, "(H, W) float32: sRGB-encoded Rec. 709 luma per texel, as the popping meter reads it")
      .def("copy", [](const ViewTexture& v) { return v; })
      .def("__repr__", [](const ViewTexture& v) {
        return "<machtex.ViewTexture " + std::to_string(v.width) + "x" + std::to_string(v.height) + ">";
      });

  pyb::class_<Frame>(m, "Frame",
                     "A rendered frame (runtime/rasterizer.h): color (H, W, 3) float32 linear RGB; proxy, coverage and\n"
                     "filled (H, W) bool (the proxy drawn; drawn and its texel seen: the metrics' mask; drawn and a\n"
                     "filled hole); depth (H, W) float32 camera-space z in metres, inf where nothing is drawn.")
      .def_readonly("width", &Frame::width)
      .def_readonly("height", &Frame::height)
      .def_property_readonly("color", [](const pyb::object& self) {
        Frame& f = self.cast<Frame&>();
        return view_of(f.color.pixels.data(), {f.height, f.width, 3}, self, true);
      })
      .def_property_readonly("proxy", [](const pyb::object& self) {
        Frame& f = self.cast<Frame&>();
        return view(pyb::dtype("bool"), {f.height, f.width}, {f.width, 1}, f.proxy.data(), self);
      })
      .def_property_readonly("coverage", [](const pyb::object& self) {
        Frame& f = self.cast<Frame&>();
        return view(pyb::dtype("bool"), {f.height, f.width}, {f.width, 1}, f.coverage.data(), self);
      })
      .def_property_readonly("filled", [](const pyb::object& self) {
        Frame& f = self.cast<Frame&>();
        return view(pyb::dtype("bool"), {f.height, f.width}, {f.width, 1}, f.filled.data(), self);
      })
      .def_property_readonly("depth", [](const pyb::object& self) {
        Frame& f = self.cast<Frame&>();
        return view_of(f.depth.data(), {f.height, f.width}, self);
      })
      .def("__repr__", [](const Frame& f) {
        return "<machtex.Frame " + std::to_string(f.width) + "x" + std::to_string(f.height) + ">";
      });
}

// A (2r + 1)^2 kernel argument.
std::vector<float> to_kernel(const pyb::handle& obj, int* radius) {
  auto k = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(obj);
  if (!k || k.ndim() != 2 || k.shape(0) != k.shape(1) || k.shape(0) % 2 != 1 || k.shape(0) > 129)
    raise("kernel: expected a square array of odd side 1..129 (its centre is the texel)");
  *radius = int(k.shape(0) / 2);
  std::vector<float> out(k.data(), k.data() + k.size());
  for (float v : out)
    if (!std::isfinite(v)) raise("kernel: must be finite");
  return out;
}

// A per-atlas-texel image argument: (H, W) or (H, W, C) float32 with the atlas's H, W.
Image to_texel_image(const SeamNeighbourhood& nb, const pyb::handle& obj) {
  Image img = to_image(obj, 0, "image");
  if (img.width != nb.width() || img.height != nb.height())
    raise("image: " + std::to_string(img.width) + "x" + std::to_string(img.height) + ", but the atlas is " +
          std::to_string(nb.width()) + "x" + std::to_string(nb.height()));
  return img;
}

void bind_neighbourhood(pyb::module_& m) {
  pyb::class_<SeamNeighbourhood>(m, "SeamNeighbourhood",
                                 "Texel neighbourhoods that continue across chart borders through the asset's seam map\n"
                                 "(runtime/seam_filter.h). Keeps its asset alive.")
      .def(pyb::init([](const Asset& a) { return std::make_unique<SeamNeighbourhood>(a.view()); }), arg("asset"),
           pyb::keep_alive<1, 2>())
      .def_property_readonly("width", &SeamNeighbourhood::width)
      .def_property_readonly("height", &SeamNeighbourhood::height)
      .def_property_readonly("has_seam_map", &SeamNeighbourhood::has_seam_map)
      .def("chart_image", [](const SeamNeighbourhood& nb) {
        std::vector<uint32_t> c(size_t(nb.width()) * nb.height());
        for (int y = 0; y < nb.height(); ++y)
          for (int x = 0; x < nb.width(); ++x) c[size_t(y) * nb.width() + x] = nb.chart_at(x, y);
        return adopt(std::move(c), {nb.height(), nb.width()});
      }, "(H, W) uint32: the chart of each atlas texel, 0xffffffff off the proxy")
      .def(
          "locate",
          [](const SeamNeighbourhood& nb, uint32_t chart, int x, int y) -> pyb::object {
            uint32_t t;
            if (!nb.locate(chart, x, y, &t)) return pyb::none();
            return pyb::int_(t);
          },
          arg("chart"), arg("x"), arg("y"),
          "The atlas texel (index y * W + x) that shows the surface at texel (x, y) as seen from `chart` (x, y\n"
          "may lie off the chart or the atlas; the seam map says where the surface continues), or None.")
      .def(
          "taps",
          [](const SeamNeighbourhood& nb, const Asset& asset, float radius) {
            if (!(radius >= 0.f) || !(radius <= 16.f)) raise("radius must be between 0 and 16 texels");
            const AssetView& a = asset.view();
            if (int(a.atlas_width) != nb.width() || int(a.atlas_height) != nb.height())
              raise("taps: the asset is not this neighbourhood's");
            const int reach = radius > 0.f ? int(std::ceil(radius)) : 0;
            std::vector<int64_t> first(a.texels.size + 1, 0);
            std::vector<uint32_t> texel;
            std::vector<int8_t> offset;
            const int w = nb.width();
            for (size_t r = 0; r < a.texels.size; ++r) {
              const int x = int(a.texels[r].texel % uint32_t(w)), y = int(a.texels[r].texel / uint32_t(w));
              const uint32_t chart = nb.chart_at(x, y);
              for (int dy = -reach; dy <= reach; ++dy)
                for (int dx = -reach; dx <= reach; ++dx) {
                  if (float(dx * dx + dy * dy) > radius * radius) continue;
                  uint32_t u;
                  if (!nb.locate(chart, x + dx, y + dy, &u)) continue;
                  texel.push_back(u);
                  offset.push_back(int8_t(dx));
                  offset.push_back(int8_t(dy));
                }
              first[r + 1] = int64_t(texel.size());
            }
            const pyb::ssize_t n = pyb::ssize_t(texel.size());
            return pyb::make_tuple(adopt(std::move(first), {pyb::ssize_t(a.texels.size + 1)}),
                                   adopt(std::move(texel), {n}), adopt(std::move(offset), {n, 2}));
          },
          arg("asset"), arg("radius"),
          "Every texel record's neighbourhood within `radius` texels (a disc, centre included), through the\n"
          "seam map, as the built-in strategies gather it: (first (records + 1,) int64 CSR offsets, texel (taps,)\n"
          "uint32 atlas index of each tap, offset (taps, 2) int8 its (dx, dy) in the record's chart's texel\n"
          "axes). Taps with nothing there (an open border) are left out. Taps are in row order (dy, then dx).");

  m.def(
      "seam_filter",
      [](const SeamNeighbourhood& nb, const pyb::handle& image, const pyb::handle& kernel, const pyb::handle& valid,
         const std::string& missing) {
        Image img = to_texel_image(nb, image);
        int radius = 0;
        const std::vector<float> k = to_kernel(kernel, &radius);
        MissingTaps mode;
        if (missing == "renormalise") mode = MissingTaps::renormalise;
        else if (missing == "centre") mode = MissingTaps::centre;
        else raise("missing must be renormalise or centre, not '" + missing + "'");
        const std::vector<uint8_t> v = to_mask(valid, nb.width(), nb.height(), "valid");
        Image out(img.width, img.height, img.channels);
        seam_filter(nb, img.pixels.data(), v.empty() ? nullptr : v.data(), img.channels, k.data(), radius, mode,
                    out.pixels.data());
        return from_image(std::move(out), pyb::array(pyb::reinterpret_borrow<pyb::object>(image)).ndim() == 2);
      },
      arg("neighbourhood"), arg("image"), arg("kernel"), arg("valid") = pyb::none(), arg("missing") = "renormalise",
      "Applies `kernel` (square, odd side, centre = the texel, rows = +y) to a per-atlas-texel image (H, W) or\n"
      "(H, W, C), C <= 4, through the seam map: taps past a chart's border read where the surface continues.\n"
      "valid (H, W), default every texel on the proxy: texels not valid are copied and never read. missing:\n"
      "'renormalise' (smoothing kernels: taps with nothing there are dropped, the rest rescaled) or 'centre'\n"
      "(derivative kernels: they read the texel's own value). Returns a new array.");
  m.def(
      "seam_gaussian_blur",
      [](const SeamNeighbourhood& nb, const pyb::handle& image, float sigma, const pyb::handle& valid) {
        if (!(sigma > 0.f) || !(sigma <= 20.f)) raise("sigma must be in (0, 20] texels");
        Image img = to_texel_image(nb, image);
        const std::vector<uint8_t> v = to_mask(valid, nb.width(), nb.height(), "valid");
        Image out(img.width, img.height, img.channels);
        seam_gaussian_blur(nb, img.pixels.data(), v.empty() ? nullptr : v.data(), img.channels, sigma, out.pixels.data());
        return from_image(std::move(out), pyb::array(pyb::reinterpret_borrow<pyb::object>(image)).ndim() == 2);
      },
      arg("neighbourhood"), arg("image"), arg("sigma"), arg("valid") = pyb::none(),
      "Gaussian blur (sigma texels, over 3 sigma) of a per-atlas-texel image through the seam map.");
}

void bind_blend_functions(pyb::module_& m) {
  m.def(
      "blend_view",
      [](const Asset& asset, const pyb::handle& viewer, const BlendOptions& options, const pyb::handle& unseen,
         const ReliefRemap* relief) {
        validate(options);
        if (relief && relief->source.size() != asset.view().texels.size)
          raise("relief: the remap is of another asset (" + std::to_string(relief->source.size()) + " records, the asset has " +
                std::to_string(asset.view().texels.size) + ")");
        ViewTexture out;
        blend_view(asset.view(), to_vec3(viewer, "viewer"), options, &out, to_vec3(unseen, "unseen_colour"), relief);
        return out;
      },
      arg("asset"), arg("viewer"), arg("options") = BlendOptions{}, arg("unseen_colour") = std::vector<float>{1, 0, 1},
      arg("relief") = nullptr,
      "The view texture for a viewer at world position `viewer` (metres) in options.mode, gutters filled\n"
      "(no seam strategy, no hole fill: Playback does those). `relief`: a ReliefRemap of this asset for this\n"
      "viewer (ReliefField.march), so that each record shows the samples the parallax march lands on.");
  m.def(
      "blend_t_n",
      [](const Asset& asset, const pyb::handle& viewer, const BlendOptions& options, const pyb::handle& unseen) {
        validate(options);
        ViewTexture out;
        std::vector<TmCandidate> candidates;
        blend_t_n(asset.view(), to_vec3(viewer, "viewer"), options, &out, &candidates, to_vec3(unseen, "unseen_colour"));
        return pyb::make_tuple(out, candidates_array(std::move(candidates)));
      },
      arg("asset"), arg("viewer"), arg("options") = BlendOptions{}, arg("unseen_colour") = std::vector<float>{1, 0, 1},
      "The t_n half of a blend, as a seam strategy sees it: (texture with rgb = sum w_i t_n,i over the k best\n"
      "and t_m_camera = the best camera, gutters NOT filled; candidates (records,) CANDIDATE_DTYPE: per texel\n"
      "record the two best samples 'sample' (2,) u4 (NO_SAMPLE: none), their normalised weights 'weight' (2,)\n"
      "f4, cameras 'camera' (2,) u2 and decoded t_m 't_m' (2, 3) f4, linear light).");
  m.def(
      "fill_gutter",
      [](const Asset& asset, ViewTexture& texture) {
        check_texture(asset.view(), texture, "texture");
        fill_gutter(asset.view(), &texture);
      },
      arg("asset"), arg("texture"), "Fills the asset's gutter texels of `texture` from their sources, in place.");
  m.def(
      "fitness_weights",
      [](const pyb::handle& penalties, const pyb::handle& border, const BlendOptions& options) {
        validate(options);
        auto p = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(penalties);
        if (!p || p.ndim() != 1) raise("penalties: expected a 1-D array (one per camera that sees the texel)");
        std::vector<float> b;
        if (!border.is_none()) {
          auto a = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(border);
          if (!a || a.ndim() != 1 || a.size() != p.size()) raise("border_weights: expected one per penalty");
          b.assign(a.data(), a.data() + a.size());
        }
        std::vector<float> w(size_t(p.size()));
        fitness_weights(p.data(), b.empty() ? nullptr : b.data(), int(p.size()), options, w.data());
        return adopt(std::move(w), {p.size()});
      },
      arg("penalties"), arg("border_weights") = pyb::none(), arg("options") = BlendOptions{},
      "One texel's fitness weights from its cameras' penalties p_i = 1 - cos(theta_i) (docs/method.md 'Blending').");
  m.def("fdi_share", &fdi_share, arg("w_best"), arg("w_second"), arg("width"),
        "fdi's share of the best camera's t_m: clamp(0.5 + (w_best - w_second) / (2 W), 0, 1).");
  m.def(
      "render_view",
      [](const Asset& asset, const ViewTexture& texture, const Camera& camera, const RenderOptions& options,
         const pyb::object& mesh) {
        check_texture(asset.view(), texture, "texture");
        check(validate(camera));
        if (camera.width > 16384 || camera.height > 16384) raise("render_view: camera larger than 16384 pixels");
        const std::shared_ptr<DrawMesh> own = draw_mesh_from(mesh);
        PlaybackOptions drawn;  // the playback's rules for a mesh of one's own and the reach
        drawn.render = options;
        if (own) drawn.mesh = own->view();
        check(check_playback(asset.view(), drawn, "render_view"));
        Frame f;
        render_asset_view(asset.view(), own ? own->view() : mesh_view(asset.view()), texture, camera, options, &f);
        return f;
      },
      arg("asset"), arg("texture"), arg("camera"), arg("options") = RenderOptions{}, arg("mesh") = pyb::none(),
      "The software rasteriser: draws the asset's proxy mesh with `texture` as `camera` sees it (pinhole,\n"
      "bilinear, depth-tested, its resolution; distortion ignored). A volume asset reads its voxels\n"
      "trilinearly at each pixel's surface point, and `mesh` (positions (n, 3), indices (m, 3)) draws another\n"
      "mesh of its surface.");

  struct PyHoleFill {
    pyb::object asset;  // keeps it alive
    std::unique_ptr<HoleFill> fill;
  };
  pyb::class_<PyHoleFill>(m, "HoleFill", "The asset's hole-fill plan (runtime/hole_fill.h): build once, apply per view.")
      .def(pyb::init([](const pyb::object& asset) {
             return PyHoleFill{asset, std::make_unique<HoleFill>(asset.cast<const Asset&>().view())};
           }),
           arg("asset"))
      .def_property_readonly("hole_count", [](const PyHoleFill& h) { return h.fill->hole_count(); },
                             "texel records no camera sees")
      .def_property_readonly("fillable_count", [](const PyHoleFill& h) { return h.fill->fillable_count(); },
                             "those connected to a seen texel, which apply() fills")
      .def(
          "apply",
          [](const PyHoleFill& h, ViewTexture& texture) {
            check_texture(h.asset.cast<const Asset&>().view(), texture, "texture");
            h.fill->apply(&texture);
          },
          arg("texture"), "Fills the holes of `texture` (a blend of this asset) in place (state FILLED).");
}

}  // namespace

// The relief march (runtime/relief.h): ReliefField over an asset with heights, its march into a
// ReliefRemap of numpy arrays.
void bind_relief(pyb::module_& m) {
  pyb::class_<ReliefRemap>(m, "ReliefRemap",
                           "A view's remap of the texel records (runtime/relief.h): record r shows record source[r]'s\n"
                           "samples, with weights computed at position[r].")
      .def_property_readonly("source", [](const ReliefRemap& r) {
        pyb::array_t<uint32_t> a(pyb::ssize_t(r.source.size()));
        std::copy(r.source.begin(), r.source.end(), a.mutable_data());
        return a;
      }, "(records,) uint32: the record whose samples the view shows at each record (a copy)")
      .def_property_readonly("position", [](const ReliefRemap& r) {
        pyb::array_t<float> a({pyb::ssize_t(r.position.size()), pyb::ssize_t(3)});
        std::memcpy(a.mutable_data(), r.position.data(), r.position.size() * sizeof(glm::vec3));
        return a;
      }, "(records, 3) float32: the surface point shown, world metres (a copy)")
      .def_readonly("moved", &ReliefRemap::moved, "records whose source is another record")
      .def_readonly("mean_fade", &ReliefRemap::mean_fade, "mean share of the viewer's own direction in the march");
  struct PyReliefField {
    pyb::object asset;  // keeps it alive
    std::unique_ptr<ReliefField> field;
  };
  pyb::class_<PyReliefField>(m, "ReliefField",
                             "What the parallax march needs of an asset, built once (runtime/relief.h ReliefField).")
      .def(pyb::init([](const pyb::object& asset) {
             return PyReliefField{asset, std::make_unique<ReliefField>(asset.cast<const Asset&>().view())};
           }),
           arg("asset"))
      .def_property_readonly("has_relief", [](const PyReliefField& f) { return f.field->has_relief(); },
                             "whether the asset has heights (without, the march is the identity)")
      .def_property_readonly("active_count", [](const PyReliefField& f) { return f.field->active_count(); },
                             "records with a height within a tile of them: the only ones that can move")
      .def(
          "march",
          [](const PyReliefField& f, const pyb::handle& viewer, const ReliefOptions& options) {
            validate_relief(options);
            ReliefRemap out;
            march_relief(*f.field, to_vec3(viewer, "viewer"), options, &out);
            return out;
          },
          arg("viewer"), arg("options") = ReliefOptions{},
          "The remap for a viewer at world position `viewer` (metres): pass it to blend_view(relief=...).");
}

void bind_blend(pyb::module_& m) {
  bind_options(m);
  bind_texture(m);
  bind_neighbourhood(m);
  bind_relief(m);
  bind_blend_functions(m);
}

}  // namespace machtex::py
