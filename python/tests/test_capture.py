"""capture of the built-in scenes and the bake of a capture."""
import numpy as np
import pytest

import machtex


def test_capture_and_bake(small, tmp_path):
    cap = small["capture"]
    assert cap.scene == "facade" and len(cap.photos) == 4 and len(cap.path_frames) == 3
    assert cap.photos[0].shape == (120, 160, 3) and cap.photos[0].dtype == np.float32
    assert cap.path_frames[0].shape == (90, 160, 3) and not cap.photos[0].flags.writeable
    assert [c.name for c in cap.photo_cameras] == ["photo_00", "photo_01", "photo_02", "photo_03"]
    assert cap.proxy_positions.shape == (4, 3) and cap.proxy_indices.shape == (2, 3)
    a = small["asset"]
    assert [c.name for c in a.cameras] == [c.name for c in cap.photo_cameras]
    assert a.file_bytes > 0 and len(a.texels) > 0 and a.encoding == "srgb8"
    half = machtex.bake(cap, str(tmp_path / "half.mtex"), encoding="half")
    assert half.encoding == "half" and half.samples.dtype == machtex.SAMPLE_HALF_DTYPE
    t_n, t_m, _ = half.decode_samples()
    assert np.all(np.isfinite(t_n)) and np.all(np.isfinite(t_m))
    cap.write(str(tmp_path / "cap"))
    assert (tmp_path / "cap" / "path" / "cameras.json").exists()
    with pytest.raises(machtex.Error, match="scene must be one of"):
        machtex.capture("castle")
    with pytest.raises(machtex.Error):
        machtex.capture(photos=0)
