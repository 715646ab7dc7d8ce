"""machtex.experiment reproduces the demo's per-mode figures (the same harness, bake/eval/experiment.h),
and measures a Python strategy with the same code as a built-in one."""
import numpy as np
import pytest

import machtex
from conftest import QUICK_MODES
from smooth import NumpySmooth


def run(asset, capture, mode, **kw):
    if "+" in mode:
        base, strategy = mode.split("+")
        return machtex.experiment(asset, capture.path_cameras, capture.path_frames, strategy=strategy, mode=base, **kw)
    return machtex.experiment(asset, capture.path_cameras, capture.path_frames, mode=mode, **kw)


@pytest.mark.parametrize("mode", QUICK_MODES)
def test_experiment_gives_the_demos_figures(quick_demo, quick_capture, mode):
    demo = quick_demo["report"]["path"]["modes"][mode]
    got = run(quick_demo["asset"], quick_capture, mode)
    assert set(got) == set(demo) and set(got["per_frame"]) == set(demo["per_frame"])
    assert got == demo  # every figure, every frame: the same code on the same inputs


def test_a_python_strategy_is_measured_like_the_builtin_one(quick_demo, quick_capture):
    a = quick_demo["asset"]
    cpp = run(a, quick_capture, "fdi+smooth")
    py = machtex.experiment(a, quick_capture.path_cameras, quick_capture.path_frames, strategy=NumpySmooth())
    assert py["mode"] == "fdi+numpy-smooth" and py["seams"] == "numpy-smooth" and py["t_n_cameras"] == 4
    for key, value in cpp.items():
        if key in ("mode", "seams", "per_frame"):
            continue
        # t_m agrees to 1e-7: a Mach band pixel may flip, nothing more.
        assert py[key] == pytest.approx(value, rel=2e-3, abs=1e-4), key


def test_experiment_step_by_step_and_from_files(quick_demo, quick_capture, tmp_path):
    a = quick_demo["asset"]
    e = machtex.Experiment(a, machtex.PlaybackOptions(), strategy="cut")
    for cam, truth in zip(quick_capture.path_cameras[:4], quick_capture.path_frames[:4]):
        frame = e.play(cam, truth)
        assert set(frame) >= {"psnr", "ssim", "mach_f1", "spurious", "missing", "edge_fidelity"}
    f = e.figures()
    assert e.frames == 4 and f["mode"] == "fdi+cut" and len(f["per_frame"]["psnr"]) == 4
    assert len(f["per_frame"]["popping"]) == 3 and e.timings["blend_ms"] > 0
    whole = machtex.experiment(a, quick_capture.path_cameras[:4], quick_capture.path_frames[:4], strategy="cut")
    assert whole == f
    # A camera file whose images are the ground truth (8-bit PNGs: close to the float truth).
    from_files = machtex.experiment(a, str(quick_demo["dir"] / "capture" / "path" / "cameras.json"), mode="linear",
                                    transition=False)
    assert from_files["per_frame"]["transition_spurious"] == []
    assert from_files["psnr_mean"] == pytest.approx(quick_demo["report"]["path"]["modes"]["linear"]["psnr_mean"], abs=0.1)


def test_experiment_errors(quick_demo, quick_capture):
    a = quick_demo["asset"]
    cams, frames = quick_capture.path_cameras, quick_capture.path_frames
    with pytest.raises(machtex.Error, match="12 camera"):
        machtex.experiment(a, cams, frames[:3])
    with pytest.raises(machtex.Error, match="truth_frames\\[0\\]"):
        machtex.experiment(a, cams[:1], [np.zeros((10, 10))])
    with pytest.raises(machtex.Error, match="ground truth of camera path_000 is 10x10"):
        machtex.experiment(a, cams[:1], [np.zeros((10, 10, 3))])
    with pytest.raises(machtex.Error, match="seams must be one of none, smooth, cut, not 'smoothest'"):
        machtex.experiment(a, cams, frames, strategy="smoothest")
    with pytest.raises(machtex.Error, match="needs mode fdi"):
        machtex.experiment(a, cams, frames, strategy=NumpySmooth(), mode="linear")
