// machtex.SeamStrategy (runtime/tm_strategy.h from Python), the built-in strategies, the view a
// strategy is shown, machtex.Playback and machtex.SeamBlender.

#include <pybind11/detail/class.h>

#include <chrono>
#include <cmath>

#include "py_bind_types.h"
#include "py_common.h"
#include "runtime/seams.h"
#include "runtime/tm_strategy.h"

namespace machtex::py {

using pyb::arg;

namespace {

// What choose(view) sees: the driver's view of one blend. Its arrays point into the driver's
// memory and keep the driver (`owner`) alive; the driver overwrites them on its next view.
struct StrategyView {
  pyb::object owner, asset;
  const AssetView* asset_view = nullptr;
  const SeamNeighbourhood* neighbourhood = nullptr;
  glm::vec3 viewer{0.f};
  const ViewTexture* t_n = nullptr;
  const std::vector<TmCandidate>* candidates = nullptr;
  std::optional<TemporalOptions> temporal;
  TmView tm_view() const {
    return TmView{*asset_view, *neighbourhood, viewer, *t_n, *candidates, temporal ? &*temporal : nullptr};
  }
};

pyb::handle python_self(const TmStrategy* strategy) {
  return pyb::detail::get_object_handle(strategy, pyb::detail::get_type_info(typeid(TmStrategy)));
}

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

}  // namespace

// The trampoline: a Python subclass of machtex.SeamStrategy as a TmStrategy. Its Python errors
// travel back through the runtime as a Status and are raised again, as themselves, when the
// driver's call returns (py_common.h pending error).
class PyTmStrategy : public TmStrategy {
 public:
  std::string name() const override {
    pyb::gil_scoped_acquire gil;
    pyb::handle self = python_self(this);
    if (!self) return "python";
    try {
      pyb::object n = pyb::getattr(self, "name", pyb::none());
      if (PyCallable_Check(n.ptr())) n = n();
      if (!n.is_none()) return pyb::str(n);
    } catch (pyb::error_already_set&) {
    }
    return pyb::str(self.get_type().attr("__name__"));
  }

  int t_n_cameras() const override {
    pyb::gil_scoped_acquire gil;
    pyb::handle self = python_self(this);
    if (!self) return 0;
    try {
      pyb::object k = pyb::getattr(self, "t_n_cameras", pyb::int_(0));
      if (PyCallable_Check(k.ptr())) k = k();
      const int v = k.cast<int>();
      return v < 0 || v > kMaxBlendCameras ? 0 : v;
    } catch (pyb::error_already_set& e) {
      set_pending_error(std::move(e));
    } catch (const pyb::cast_error&) {
    }
    return 0;
  }

  Status prepare(const AssetView& asset, const SeamNeighbourhood&) override {
    pyb::gil_scoped_acquire gil;
    pyb::handle self = python_self(this);
    pyb::object asset_obj = current_asset();
    if (!self || asset_obj.is_none()) return Status::error(name() + ": prepare() outside a machtex call");
    try {
      pyb::object fn = pyb::getattr(self, "prepare", pyb::none());
      // The strategy gets a neighbourhood of its own (it may keep it; the driver's goes with it).
      pyb::object nb = pyb::module_::import("machtex").attr("SeamNeighbourhood")(asset_obj);
      if (!fn.is_none()) fn(asset_obj, nb);
    } catch (pyb::error_already_set& e) {
      const std::string message = name() + ".prepare: " + first_line(e.what());
      set_pending_error(std::move(e));
      return Status::error(message);
    }
    return Status::ok();
  }

  Status choose(const TmView& view, TmOutput* out) override {
    pyb::gil_scoped_acquire gil;
    pyb::handle self = python_self(this);
    pyb::object owner = current_owner();
    if (!self || owner.is_none()) return Status::error(name() + ": choose() outside a machtex call");
    pyb::object result;
    try {
      StrategyView v;
      v.owner = owner;
      v.asset = current_asset();
      v.asset_view = &view.asset;
      v.neighbourhood = &view.neighbourhood;
      v.viewer = view.viewer;
      v.t_n = &view.t_n;
      v.candidates = &view.candidates;
      if (view.temporal) v.temporal = *view.temporal;
      result = pyb::getattr(self, "choose")(pyb::cast(std::move(v)));
    } catch (pyb::error_already_set& e) {
      const std::string message = name() + ".choose: " + first_line(e.what());
      set_pending_error(std::move(e));
      return Status::error(message);
    }
    return apply(result, view, out);
  }

  void reset() override {
    pyb::gil_scoped_acquire gil;
    pyb::handle self = python_self(this);
    if (!self) return;
    try {
      pyb::object fn = pyb::getattr(self, "reset", pyb::none());
      if (!fn.is_none()) fn();
    } catch (pyb::error_already_set& e) {
      set_pending_error(std::move(e));
    }
  }

 private:
  // choose()'s answer: t_m (records, 3), (t_m, cameras (records,)), or shares (records,).
  Status apply(const pyb::object& result, const TmView& view, TmOutput* out) const {
    const size_t records = view.candidates.size();
    const std::string who = name() + ".choose";
    const std::string expected = "; expected t_m (" + std::to_string(records) + ", 3), a tuple (t_m, cameras (" +
                                 std::to_string(records) + ",)), or shares (" + std::to_string(records) + ",)";
    pyb::object t_m_obj = result, cameras_obj = pyb::none();
    if (pyb::isinstance<pyb::tuple>(result)) {
      pyb::tuple t = result;
      if (t.size() != 2) return Status::error(who + " returned a tuple of " + std::to_string(t.size()) + expected);
      t_m_obj = t[0];
      cameras_obj = t[1];
    }
    auto t_m = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(t_m_obj);
    if (!t_m) {
      PyErr_Clear();
      return Status::error(who + " returned " + std::string(pyb::str(pyb::type::of(t_m_obj).attr("__name__"))) + expected);
    }
    auto shape_text = [&]() {
      std::string s = "(";
      for (pyb::ssize_t i = 0; i < t_m.ndim(); ++i) s += (i ? ", " : "") + std::to_string(t_m.shape(i));
      return s + (t_m.ndim() == 1 ? ",)" : ")");
    };
    const AssetView& a = view.asset;
    auto where = [&](size_t r) {
      const uint32_t t = a.texels[r].texel;
      return "texel record " + std::to_string(r) + " (atlas texel " + std::to_string(t % a.atlas_width) + ", " +
             std::to_string(t / a.atlas_width) + ")";
    };
    const bool shares = t_m.ndim() == 1 && size_t(t_m.shape(0)) == records && cameras_obj.is_none();
    const bool full = t_m.ndim() == 2 && size_t(t_m.shape(0)) == records && t_m.shape(1) == 3;
    if (!shares && !full) return Status::error(who + " returned an array of shape " + shape_text() + expected);
    if (shares) {
      const size_t bad = first_bad_share(view.candidates, t_m.data());
      if (bad < records)
        return Status::error(who + " returned share " + std::to_string(t_m.data()[bad]) + " (not in [0, 1]) at " + where(bad));
      out->set_all_shares(t_m.data());
      return Status::ok();
    }
    const size_t bad = first_bad_t_m(view.candidates, t_m.data());
    if (bad < records) return Status::error(who + " returned a non-finite t_m at " + where(bad));
    std::vector<uint16_t> cameras;
    if (!cameras_obj.is_none()) {
      auto c = pyb::array_t<int64_t, pyb::array::c_style | pyb::array::forcecast>::ensure(cameras_obj);
      if (!c || c.ndim() != 1 || size_t(c.shape(0)) != records) {
        PyErr_Clear();
        return Status::error(who + " returned cameras that are not (" + std::to_string(records) + ",) integers");
      }
      cameras.resize(records);
      for (size_t r = 0; r < records; ++r) {
        const int64_t v = c.data()[r];
        if ((v < 0 || v >= int64_t(a.cameras.size())) && v != kNoCamera)
          return Status::error(who + " returned camera " + std::to_string(v) + " at " + where(r) + ", not one of the " +
                               std::to_string(a.cameras.size()) + " cameras (or NO_CAMERA)");
        cameras[r] = uint16_t(v);
      }
    }
    out->set_all(t_m.data(), cameras.empty() ? nullptr : cameras.data());
    return Status::ok();
  }
};

std::shared_ptr<TmStrategy> strategy_from(const pyb::object& strategy, PlaybackOptions* options) {
  if (strategy.is_none()) return nullptr;
  if (pyb::isinstance<pyb::str>(strategy)) {
    options->seams.strategy = parse_strategy(strategy.cast<std::string>());
    validate(*options);
    return nullptr;
  }
  if (pyb::isinstance<SeamOptions>(strategy)) {
    options->seams = strategy.cast<SeamOptions>();
    validate(*options);
    return nullptr;
  }
  if (!pyb::isinstance<TmStrategy>(strategy))
    raise("strategy: expected None, 'smooth', 'cut', a SeamOptions or a machtex.SeamStrategy, not " +
          std::string(pyb::str(pyb::type::of(strategy).attr("__name__"))));
  std::shared_ptr<TmStrategy> s = strategy.cast<std::shared_ptr<TmStrategy>>();
  if (options->blend.mode != BlendMode::fdi)
    raise("a seam strategy needs mode fdi (a strategy chooses fdi's t_m), not " + std::string(to_string(options->blend.mode)));
  return s;
}

namespace {

struct PyPlayback {
  pyb::object asset, strategy;
  std::unique_ptr<Playback> playback;
  std::shared_ptr<DrawMesh> mesh;  // a volume asset's mesh of one's own (PlaybackOptions::mesh)
};

struct PySeamBlender {
  pyb::object asset, strategy;
  std::unique_ptr<SeamBlender> blender;
  ViewTexture texture;
};

pyb::dict timings_dict(const PlaybackTimings& t) {
  pyb::dict d;
  d["blend_seconds"] = t.blend_seconds;
  d["fill_seconds"] = t.fill_seconds;
  d["render_seconds"] = t.render_seconds;
  d["blends"] = t.blends;
  d["renders"] = t.renders;
  d["blend_ms"] = t.blends ? 1e3 * t.blend_seconds / t.blends : 0.0;
  d["render_ms"] = t.renders ? 1e3 * t.render_seconds / t.renders : 0.0;
  return d;
}

// A built-in (C++) strategy's answer as arrays: (t_m (records, 3), cameras (records,)).
pyb::tuple builtin_choose(TmStrategy& s, const StrategyView& v) {
  const size_t n = v.candidates->size();
  std::vector<float> t_m(3 * n);
  std::vector<uint16_t> cameras(n);
  TmOutput out(*v.asset_view, *v.candidates, t_m.data(), cameras.data());
  check(s.choose(v.tm_view(), &out));
  return pyb::make_tuple(adopt(std::move(t_m), {pyb::ssize_t(n), 3}), adopt(std::move(cameras), {pyb::ssize_t(n)}));
}

void bind_strategy_classes(pyb::module_& m) {
  pyb::class_<StrategyView>(m, "StrategyView",
                            "What a seam strategy's choose(view) is shown for one view (runtime/tm_strategy.h TmView). The\n"
                            "arrays are read-only views of the driver's buffers, without copies, valid until its next view\n"
                            "(copy what you keep). Per texel record r (the asset's record order, asset.texels[r]):\n"
                            "candidates[r] holds the two best samples with their normalised weights, cameras and t_m.")
      .def_property_readonly("asset", [](const StrategyView& v) { return v.asset; })
      .def_property_readonly("viewer", [](const StrategyView& v) { return from_vec3(v.viewer); },
                             "(3,) float32: the viewer's world position, metres")
      .def_property_readonly("records", [](const StrategyView& v) { return v.candidates->size(); }, "texel records")
      .def_property_readonly("t_n", [](const StrategyView& v) {
        return view_of(v.t_n->rgb.data(), {v.t_n->height, v.t_n->width, 3}, v.owner);
      }, "(H, W, 3) float32: the view's t_n blend over t_n_cameras, linear light (atlas layout)")
      .def_property_readonly("state", [](const StrategyView& v) {
        return view_of(v.t_n->state.data(), {v.t_n->height, v.t_n->width}, v.owner);
      }, "(H, W) uint8 texel states (ViewTexture.SEEN, ...)")
      .def_property_readonly("best_camera", [](const StrategyView& v) {
        return view_of(v.t_n->t_m_camera.data(), {v.t_n->height, v.t_n->width}, v.owner);
      }, "(H, W) uint16: each texel's best camera (NO_CAMERA where unseen)")
      .def_property_readonly("candidates", [](const StrategyView& v) {
        return view(candidate_dtype(), {pyb::ssize_t(v.candidates->size())}, {pyb::ssize_t(sizeof(TmCandidate))},
                    v.candidates->data(), v.owner);
      }, "(records,) CANDIDATE_DTYPE: 'sample' (2,) u4 (NO_SAMPLE: none; sample[0] NO_SAMPLE = unseen record),\n"
         "'weight' (2,) f4 normalised fitness weights, 'camera' (2,) u2, 't_m' (2, 3) f4 linear light")
      .def_property_readonly("candidate_camera", [](const StrategyView& v) {
        return view(pyb::dtype::of<uint16_t>(), {pyb::ssize_t(v.candidates->size()), 2},
                    {pyb::ssize_t(sizeof(TmCandidate)), 2}, &v.candidates->data()->camera[0], v.owner);
      }, "(records, 2) uint16 view: the two best cameras (NO_CAMERA without)")
      .def_property_readonly("candidate_weight", [](const StrategyView& v) {
        return view(pyb::dtype::of<float>(), {pyb::ssize_t(v.candidates->size()), 2},
                    {pyb::ssize_t(sizeof(TmCandidate)), 4}, &v.candidates->data()->weight[0], v.owner);
      }, "(records, 2) float32 view: their normalised weights (0 without)")
      .def_property_readonly("candidate_t_m", [](const StrategyView& v) {
        return view(pyb::dtype::of<float>(), {pyb::ssize_t(v.candidates->size()), 2, 3},
                    {pyb::ssize_t(sizeof(TmCandidate)), 12, 4}, &v.candidates->data()->t_m[0][0], v.owner);
      }, "(records, 2, 3) float32 view: their t_m, linear light (0 without)")
      .def_property_readonly("seen", [](const StrategyView& v) {
        std::vector<uint8_t> s(v.candidates->size());
        for (size_t r = 0; r < s.size(); ++r) s[r] = (*v.candidates)[r].sample[0] != kNoSample;
        return adopt(std::move(s), {pyb::ssize_t(s.size())}).attr("astype")("bool");
      }, "(records,) bool: records some camera sees (the others are never set)")
      .def_property_readonly("temporal", [](const StrategyView& v) -> pyb::object {
        if (!v.temporal) return pyb::none();
        return pyb::cast(*v.temporal);
      }, "TemporalOptions when state from earlier views may be used, None when the answer must depend on this view alone");

  pyb::class_<TmStrategy, PyTmStrategy, std::shared_ptr<TmStrategy>>(
      m, "SeamStrategy",
      "Base class of seam strategies: subclass it (call super().__init__()) to choose fdi's t_m yourself.\n\n"
      "  name             str (attribute or method): reports call the mode 'fdi+<name>'\n"
      "  t_n_cameras      int (attribute or method): cameras t_n is blended over, 0 = the blend's k\n"
      "  prepare(asset, neighbourhood)  once per asset, before its first view (optional)\n"
      "  choose(view)     per view (a StrategyView); returns, for every texel record, either t_m\n"
      "                   (records, 3) linear RGB, or (t_m, cameras (records,)) naming the camera each\n"
      "                   texel's t_m mostly comes from (default: its best), or shares (records,) in\n"
      "                   [0, 1] of the best candidate's t_m against the second's. Unseen records are\n"
      "                   ignored. Non-finite values or a wrong shape raise machtex.Error; an exception\n"
      "                   raised in choose comes out of the Playback / experiment call as itself.\n"
      "  reset()          forget state kept between views (optional)\n"
      "State between views is the strategy's own; view.temporal is None when it must not be used.\n"
      "A strategy serves one Playback at a time.")
      .def(pyb::init_alias<>())
      .def(
          "prepare",
          [](TmStrategy& s, const pyb::object& asset, const SeamNeighbourhood& nb) {
            if (dynamic_cast<PyTmStrategy*>(&s)) return;  // a Python strategy without prepare()
            check(s.prepare(asset.cast<const Asset&>().view(), nb));
          },
          arg("asset"), arg("neighbourhood"), pyb::keep_alive<1, 2>(),
          "Built-in strategies: build their neighbourhood taps for `asset` (Python subclasses: a no-op).")
      .def(
          "choose",
          [](TmStrategy& s, const StrategyView& v) -> pyb::object {
            if (dynamic_cast<PyTmStrategy*>(&s)) {
              PyErr_SetString(PyExc_NotImplementedError, "SeamStrategy subclasses define choose(view)");
              throw pyb::error_already_set();
            }
            return builtin_choose(s, v);
          },
          arg("view"), "Built-in strategies: their answer for `view` as (t_m (records, 3), cameras (records,)).")
      .def("reset", [](TmStrategy& s) {
        if (!dynamic_cast<PyTmStrategy*>(&s)) s.reset();
      }, "Forget the state kept between views.");

  pyb::class_<BuiltinSeams, TmStrategy, std::shared_ptr<BuiltinSeams>>(
      m, "BuiltinSeams",
      "The built-in strategies smooth and cut (runtime/seams.h) as SeamStrategy objects: SeamOptions or keywords.\n"
      "In a Playback they run in C++; from Python, choose(view) returns their answer as arrays (after\n"
      "prepare(asset, neighbourhood)), so a Python strategy can build on them.")
      .def(pyb::init([](const SeamOptions& o) {
             validate(o);
             if (o.strategy == SeamStrategy::none) raise("BuiltinSeams: strategy must be smooth or cut, not none");
             return std::make_shared<BuiltinSeams>(o);
           }),
           arg("options"))
      .def(pyb::init([](const std::string& strategy, int t_n_cameras, float radius, float edge_threshold, int cut_tile) {
             const SeamOptions o = seam_options(strategy, t_n_cameras, radius, edge_threshold, cut_tile);
             if (o.strategy == SeamStrategy::none) raise("BuiltinSeams: strategy must be smooth or cut, not none");
             return std::make_shared<BuiltinSeams>(o);
           }),
           arg("strategy") = "smooth", arg("t_n_cameras") = SeamOptions{}.t_n_cameras, arg("radius") = SeamOptions{}.radius,
           arg("edge_threshold") = SeamOptions{}.edge_threshold, arg("cut_tile") = SeamOptions{}.cut_tile)
      .def_property_readonly("name", &BuiltinSeams::name)
      .def_property_readonly("t_n_cameras", &BuiltinSeams::t_n_cameras)
      .def_property_readonly("options", &BuiltinSeams::options)
      .def_property_readonly("structure_count", &BuiltinSeams::structure_count, "cut's edge structures (after prepare)");
}

void bind_drivers(pyb::module_& m) {
  pyb::class_<PyPlayback>(m, "Playback",
                          "The playback object (runtime/playback.h): plays views one after another through the blend, the\n"
                          "seam strategy (options.seams, or `strategy`: a SeamStrategy, 'smooth', 'cut'), the hole fill and\n"
                          "the rasteriser, keeping the temporal state between them. Keeps its asset and strategy alive.\n"
                          "mesh: a volume asset drawn on another mesh of its surface, (positions (n, 3), indices (m, 3))\n"
                          "(copied); an atlas asset refuses one.")
      .def(pyb::init([](const pyb::object& asset, PlaybackOptions options, const pyb::object& strategy,
                        const pyb::object& mesh) {
             validate(options);
             std::shared_ptr<TmStrategy> s = strategy_from(strategy, &options);
             PyPlayback p{asset, strategy, nullptr, draw_mesh_from(mesh)};
             const AssetView& a = asset.cast<const Asset&>().view();
             if (p.mesh) options.mesh = p.mesh->view();
             check(check_playback(a, options, "asset"));
             {
               CallScope scope(pyb::none(), asset);
               p.playback = s ? std::make_unique<Playback>(a, options, s) : std::make_unique<Playback>(a, options);
             }
             check(p.playback->status());
             return p;
           }),
           arg("asset"), arg("options") = PlaybackOptions{}, arg("strategy") = pyb::none(), arg("mesh") = pyb::none())
      .def(
          "render",
          [](const pyb::object& self, const Camera& camera) {
            PyPlayback& p = self.cast<PyPlayback&>();
            check(validate(camera));
            CallScope scope(self, p.asset);
            const Frame& f = p.playback->render(camera);
            check(p.playback->status());
            return f;
          },
          arg("camera"), "Blends and renders the next view at the camera's resolution; returns the Frame (a copy).")
      .def(
          "blend",
          [](const pyb::object& self, const Camera& camera) {
            PyPlayback& p = self.cast<PyPlayback&>();
            check(validate(camera));
            CallScope scope(self, p.asset);
            const ViewTexture& t = p.playback->blend(camera);
            check(p.playback->status());
            return t;
          },
          arg("camera"), "Blends the next view (viewer at the camera's centre); returns the ViewTexture (a copy).")
      .def_property_readonly("texture", [](const PyPlayback& p) { return p.playback->texture(); }, "the last view's (a copy)")
      .def_property_readonly("frame", [](const PyPlayback& p) { return p.playback->frame(); }, "the last frame (a copy)")
      .def_property_readonly("views_played", [](const PyPlayback& p) { return p.playback->views_played(); })
      .def_property_readonly("mode_name", [](const PyPlayback& p) { return p.playback->mode_name(); },
                             "'fdi', 'fdi+smooth', 'fdi+<your strategy's name>'")
      .def_property_readonly("options", [](const PyPlayback& p) { return p.playback->options(); })
      .def_property_readonly("timings", [](const PyPlayback& p) { return timings_dict(p.playback->timings()); },
                             "wall-clock seconds since construction or reset(): blend (strategy and hole fill included),\n"
                             "fill, render, their counts, and blend_ms / render_ms per view")
      .def("reset", [](const pyb::object& self) {
        PyPlayback& p = self.cast<PyPlayback&>();
        CallScope scope(self, p.asset);
        p.playback->reset();
        raise_pending_error();
      }, "Forgets the temporal state, views_played and timings.");

  pyb::class_<PySeamBlender>(m, "SeamBlender",
                             "A seam strategy's blend without the rest of the playback (runtime/seams.h): t_n over the\n"
                             "strategy's cameras, its t_m, the gutters. `strategy`: a SeamStrategy, 'smooth', 'cut' or a\n"
                             "SeamOptions.")
      .def(pyb::init([](const pyb::object& asset, const BlendOptions& blend, const pyb::object& strategy) {
             validate(blend);
             PlaybackOptions options;
             options.blend = blend;
             std::shared_ptr<TmStrategy> s = strategy_from(strategy, &options);
             if (!s) s = make_seam_strategy(options.seams);
             if (!s) raise("SeamBlender: strategy must be smooth, cut or a machtex.SeamStrategy");
             PySeamBlender b{asset, strategy, nullptr, {}};
             {
               CallScope scope(pyb::none(), asset);
               b.blender = std::make_unique<SeamBlender>(asset.cast<const Asset&>().view(), options.blend, s);
             }
             check(b.blender->status());
             return b;
           }),
           arg("asset"), arg("blend") = BlendOptions{}, arg("strategy") = "smooth")
      .def(
          "blend",
          [](const pyb::object& self, const pyb::handle& viewer, const pyb::object& temporal, const pyb::handle& unseen) {
            PySeamBlender& b = self.cast<PySeamBlender&>();
            std::optional<TemporalOptions> t;
            if (!temporal.is_none()) {
              t = temporal.cast<TemporalOptions>();
              validate(*t);
            }
            CallScope scope(self, b.asset);
            b.blender->blend(to_vec3(viewer, "viewer"), &b.texture, to_vec3(unseen, "unseen_colour"), t ? &*t : nullptr);
            check(b.blender->status());
            return b.texture;
          },
          arg("viewer"), arg("temporal") = pyb::none(), arg("unseen_colour") = std::vector<float>{1, 0, 1},
          "The view of a viewer at `viewer` (world metres); with `temporal` (TemporalOptions) the strategy may\n"
          "use state from the views before. Returns the ViewTexture (a copy).")
      .def("reset", [](const pyb::object& self) {
        PySeamBlender& b = self.cast<PySeamBlender&>();
        CallScope scope(self, b.asset);
        b.blender->reset();
        raise_pending_error();
      })
      .def_property_readonly("structure_count", [](const PySeamBlender& b) { return b.blender->structure_count(); })
      .def_property_readonly("blend_options", [](const PySeamBlender& b) { return b.blender->blend_options(); });
}

}  // namespace

void bind_strategy(pyb::module_& m) {
  bind_strategy_classes(m);
  bind_drivers(m);
}

}  // namespace machtex::py
