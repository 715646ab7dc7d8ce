"""The metrics from Python: the properties docs/method.md 'The Mach band metric' states."""
import numpy as np
import pytest

import machtex


def test_metric_properties(small):
    truth = np.ascontiguousarray(small["capture"].path_frames[0])
    assert machtex.psnr(truth, truth) == float("inf")
    assert np.isnan(machtex.psnr(truth, truth, np.zeros(truth.shape[:2], bool)))
    y = machtex.srgb_luma(truth)
    assert y.shape == truth.shape[:2] and 0 <= y.min() and y.max() <= 1
    assert machtex.ssim(y, y) == pytest.approx(1.0)
    bands = machtex.mach_bands(y)
    assert bands.count == bands.bands.sum() > 0 and bands.response.shape == y.shape
    assert not bands.eroded[:6].any()  # the border is always outside the eroded mask
    same = machtex.compare_mach_bands(bands, bands)
    assert same["spurious"] == same["missing"] == 0 and same["mach_f1"] == 1
    flat = machtex.mach_bands(np.full_like(y, 0.5))
    assert flat.count == 0
    blurred = machtex.compare_mach_bands(flat, bands)
    assert blurred["missing"] == bands.count and blurred["mach_f1"] == 0
    everywhere = np.ones(y.shape, bool)
    assert machtex.spurious_mach_bands_in(bands, flat, everywhere) == bands.count
    frame = machtex.measure_frame(truth, truth)
    assert frame["mach_f1"] == 1 and frame["ssim"] == pytest.approx(1.0)
    noisy = np.clip(truth + np.random.default_rng(1).normal(0, 0.02, truth.shape), 0, 1).astype(np.float32)
    assert machtex.measure_frame(noisy, truth)["psnr"] == pytest.approx(machtex.psnr(noisy, truth), rel=1e-9)


def test_popping_meter():
    meter = machtex.PoppingMeter()
    a = np.zeros(100, np.float32)
    meter.add_view(a)
    meter.add_view(a)
    b = a.copy()
    b[:10] = 0.5
    meter.add_view(b, np.arange(100) < 50)  # 10 of the 50 seen in both change
    r = meter.result()
    assert r["fractions"] == [0.0, 0.2] and r["percentile_95"] == pytest.approx(0.19)
    with pytest.raises(machtex.Error, match="first view had 100"):
        meter.add_view(np.zeros(99))
    assert machtex.percentile([0.0, 1.0], 50) == 0.5
