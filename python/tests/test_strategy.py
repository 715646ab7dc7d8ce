"""Seam strategies written in Python: smooth.py matches the C++ fdi+smooth texel for texel over a
path; a Python strategy plugs into Playback like the built-in ones; its bad answers and its
exceptions come out as Python exceptions, never as a crash."""
import gc

import numpy as np
import pytest

import machtex
from conftest import texture_bytes
from smooth import NumpySmooth


def path_cameras(quick_demo):
    return machtex.read_cameras(str(quick_demo["dir"] / "capture" / "path" / "cameras.json"))


@pytest.mark.parametrize("temporal", [True, False])
def test_smooth_py_matches_the_cpp_strategy_over_the_path(quick_demo, temporal):
    a = quick_demo["asset"]
    cpp = machtex.Playback(a, machtex.PlaybackOptions(seams=machtex.SeamOptions(strategy="smooth"),
                                                       temporal=machtex.TemporalOptions(enabled=temporal)))
    py = machtex.Playback(a, machtex.PlaybackOptions(temporal=machtex.TemporalOptions(enabled=temporal)),
                          strategy=NumpySmooth())
    assert py.mode_name == "fdi+numpy-smooth" and cpp.mode_name == "fdi+smooth"
    mixed = 0
    for cam in path_cameras(quick_demo):
        x, y = cpp.blend(cam), py.blend(cam)
        assert np.array_equal(x.state, y.state)
        assert np.max(np.abs(x.rgb - y.rgb)) <= 1e-5, cam.name  # per channel, texel for texel
        # The camera with the largest share: the same but where two shares tie (C++ keeps the first
        # neighbour's in raster order, smooth.py the label's or the lowest index).
        assert np.mean(x.t_m_camera == y.t_m_camera) > 0.999, cam.name
        mixed += len(np.unique(x.t_m_camera[x.state == machtex.ViewTexture.SEEN])) > 1
    assert mixed > 0  # the path does show label changes


def test_smooth_py_matches_across_chart_borders(folded, quick_demo):
    cams = path_cameras(quick_demo)[::3]
    cpp = machtex.Playback(folded, machtex.PlaybackOptions(seams=machtex.SeamOptions(strategy="smooth")))
    py = machtex.Playback(folded, machtex.PlaybackOptions(), strategy=NumpySmooth())
    for cam in cams:
        assert np.max(np.abs(cpp.blend(cam).rgb - py.blend(cam).rgb)) <= 1e-5


class Delegate(machtex.SeamStrategy):
    """Returns the built-in strategy's answer: the cost of a strategy in Python, and nothing else."""

    def __init__(self, kind="smooth"):
        super().__init__()
        self.inner = machtex.BuiltinSeams(kind)
        self.name, self.t_n_cameras = "delegate", self.inner.t_n_cameras
        self.prepares = self.resets = 0
        self.temporal_seen = []

    def prepare(self, asset, neighbourhood):
        self.prepares += 1
        self.inner.prepare(asset, neighbourhood)

    def choose(self, view):
        self.temporal_seen.append(view.temporal is not None)
        return self.inner.choose(view)

    def reset(self):
        self.resets += 1
        self.inner.reset()


@pytest.mark.parametrize("kind", ["smooth", "cut"])
def test_a_python_strategy_returning_the_builtin_answer_is_the_builtin_byte_for_byte(small, kind):
    a = small["asset"]
    cams = small["capture"].path_cameras
    delegate = Delegate(kind)
    py = machtex.Playback(a, machtex.PlaybackOptions(), strategy=delegate)
    cpp = machtex.Playback(a, machtex.PlaybackOptions(seams=machtex.SeamOptions(strategy=kind)))
    for cam in cams + cams[::-1]:
        assert texture_bytes(py.blend(cam)) == texture_bytes(cpp.blend(cam))
        assert np.array_equal(py.frame.color, cpp.frame.color)
    assert delegate.prepares == 1 and delegate.temporal_seen == [True] * (2 * len(cams))
    py.reset()
    assert delegate.resets == 1
    alone = Delegate(kind)
    stateless = machtex.Playback(a, machtex.PlaybackOptions(temporal=machtex.TemporalOptions(enabled=False)),
                                 strategy=alone)
    stateless.blend(cams[0])
    assert alone.temporal_seen == [False]  # view.temporal is None without temporal coherence
    blender = machtex.SeamBlender(a, strategy=Delegate(kind))
    out = blender.blend(cams[0].center())
    ref = machtex.SeamBlender(a, strategy=kind).blend(cams[0].center())
    assert texture_bytes(out) == texture_bytes(ref)


class Answer(machtex.SeamStrategy):
    def __init__(self, answer):
        super().__init__()
        self.answer = answer

    def choose(self, view):
        return self.answer(view)


def test_shares_and_cameras_are_taken(small):
    a = small["asset"]
    cam = small["capture"].path_cameras[0]
    best = machtex.Playback(a, machtex.PlaybackOptions(holes="flag"), strategy=Answer(lambda v: np.ones(v.records)))
    texture = best.blend(cam)
    # Share 1 of the best candidate, t_n over the two best: fdi at width 0.
    fdi0 = machtex.blend_view(a, cam.center(), machtex.BlendOptions(fdi_width=0))
    seen = texture.state == machtex.ViewTexture.SEEN
    assert np.allclose(texture.rgb[seen], fdi0.rgb[seen], atol=2e-5)
    assert best.mode_name == "fdi+Answer"  # a strategy without a name: its class's
    zero = machtex.Playback(a, machtex.PlaybackOptions(holes="flag"),
                            strategy=Answer(lambda v: (np.zeros((v.records, 3)), np.full(v.records, 2))))
    t = zero.blend(cam)
    assert np.all(t.t_m_camera[t.state == machtex.ViewTexture.SEEN] == 2)
    t_n, _ = machtex.blend_t_n(a, cam.center())
    assert np.array_equal(t.rgb[seen], t_n.rgb[seen])


@pytest.mark.parametrize("answer, message", [
    (lambda v: np.full((v.records, 3), np.nan), "non-finite t_m at texel record 0"),
    (lambda v: np.zeros((v.records, 2)), r"shape \(\d+, 2\); expected t_m \(\d+, 3\)"),
    (lambda v: np.zeros(5), r"shape \(5,\)"),
    (lambda v: np.full(v.records, 1.5), "share 1.5"),
    (lambda v: "nonsense", "returned str"),
    (lambda v: (np.zeros((v.records, 3)), np.full(v.records, 99)), "camera 99"),
    (lambda v: (np.zeros((v.records, 3)),), "tuple of 1"),
])
def test_bad_answers_raise(small, answer, message):
    a = small["asset"]
    pb = machtex.Playback(a, machtex.PlaybackOptions(), strategy=Answer(answer))
    with pytest.raises(machtex.Error, match=message):
        pb.render(small["capture"].path_cameras[0])
    # The playback goes on: a good answer next time works.
    pb2 = machtex.Playback(a, machtex.PlaybackOptions(), strategy=Answer(lambda v: np.ones(v.records)))
    pb2.render(small["capture"].path_cameras[0])


def test_exceptions_in_a_strategy_come_out_as_themselves(small):
    a = small["asset"]

    class Broken(machtex.SeamStrategy):
        def choose(self, view):
            raise KeyError("my bug")

    pb = machtex.Playback(a, machtex.PlaybackOptions(), strategy=Broken())
    with pytest.raises(KeyError, match="my bug"):
        pb.render(small["capture"].path_cameras[0])

    class NoChoose(machtex.SeamStrategy):
        pass

    with pytest.raises(NotImplementedError):
        machtex.Playback(a, strategy=NoChoose()).blend(a.cameras[0])

    class BadPrepare(machtex.SeamStrategy):
        def prepare(self, asset, neighbourhood):
            raise RuntimeError("cannot prepare")

        def choose(self, view):
            return np.ones(view.records)

    with pytest.raises(RuntimeError, match="cannot prepare"):
        machtex.Playback(a, strategy=BadPrepare())
    with pytest.raises(machtex.Error, match="needs mode fdi"):
        machtex.Playback(a, machtex.PlaybackOptions(blend=machtex.BlendOptions(mode="linear")), strategy=Broken())
    with pytest.raises(machtex.Error, match="strategy: expected"):
        machtex.Playback(a, strategy=42)


def test_the_view_and_the_strategy_stay_alive(small):
    a = small["asset"]
    kept = []

    class Keeper(machtex.SeamStrategy):
        def choose(self, view):
            kept.append((view.t_n, view.candidates, view.candidate_t_m))
            assert view.t_n.shape == a.atlas_shape + (3,) and not view.t_n.flags.writeable
            assert view.candidates.dtype == machtex.CANDIDATE_DTYPE and len(view.candidates) == view.records
            assert np.array_equal(view.candidate_t_m, view.candidates["t_m"])
            assert np.array_equal(view.seen, view.candidates["sample"][:, 0] != machtex.NO_SAMPLE)
            return np.ones(view.records)

    pb = machtex.Playback(a, strategy=Keeper())  # the only reference to the strategy
    gc.collect()
    pb.blend(a.cameras[0])
    pb.blend(a.cameras[1])
    del pb
    gc.collect()
    t_n, candidates, t_m = kept[-1]
    assert np.isfinite(t_n).all() and np.isfinite(t_m).all() and len(candidates) == len(a.texels)
