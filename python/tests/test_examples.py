"""The examples: smooth.py stays within its 60 lines; the new strategy runs through the harness."""
import pathlib

import numpy as np

import machtex
from bilateral import BilateralLabels

EXAMPLES = pathlib.Path(__file__).resolve().parent.parent / "examples"


def test_smooth_py_is_short():
    assert len((EXAMPLES / "smooth.py").read_text().splitlines()) <= 60


def test_bilateral_runs_through_the_harness(quick_demo, quick_capture):
    f = machtex.experiment(quick_demo["asset"], quick_capture.path_cameras, quick_capture.path_frames,
                           strategy=BilateralLabels())
    assert f["mode"] == "fdi+bilateral" and f["temporal"]
    assert np.all(np.isfinite(f["per_frame"]["psnr"])) and 0 < f["mach_f1_mean"] <= 1
