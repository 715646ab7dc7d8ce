"""machtex.Asset: zero-copy read-only views with runtime/ASSET_FORMAT.md's shapes and dtypes; bad
files raise machtex.Error with the command-line tools' messages."""
import os
import subprocess

import numpy as np
import pytest

import machtex
from conftest import tool


def test_arrays_have_the_format_tables_layouts(quick_demo):
    a = quick_demo["asset"]
    n, s = len(a.texels), len(a.samples)
    assert a.texels.dtype.itemsize == 24 and a.texels.dtype == machtex.TEXEL_DTYPE
    assert [a.texels.dtype.fields[f][1] for f in ("texel", "position", "normal", "flags")] == [0, 4, 16, 20]
    assert a.samples.dtype == machtex.SAMPLE8_DTYPE and a.samples.dtype.itemsize == 10
    assert a.samples.dtype.fields["t_m"][0] == np.dtype(("i1", (3,)))
    assert a.sample_offsets.shape == (n + 1,) and a.sample_offsets.dtype == np.uint64
    assert a.sample_offsets[0] == 0 and a.sample_offsets[-1] == s and np.all(np.diff(a.sample_offsets.astype(np.int64)) >= 0)
    assert np.all(np.diff(a.texels["texel"].astype(np.int64)) > 0)  # strictly ascending
    assert a.texels["texel"].max() < a.atlas_width * a.atlas_height
    assert a.positions.shape[1] == 3 and a.uvs.shape == (len(a.positions), 2) and a.indices.shape[1] == 3
    assert a.indices.max() < len(a.positions)
    assert a.texels["position"].shape == (n, 3) and a.texels["position"].dtype == np.float32
    # Per texel record, samples are in strictly ascending camera order.
    rec = a.sample_records()
    cam = a.samples["camera"].astype(np.int64)
    same = rec[1:] == rec[:-1]
    assert np.all(cam[1:][same] > cam[:-1][same])
    assert cam.max() < len(a.cameras)
    # The façade's proxy is one chart: no seam map, no crossings.
    assert len(a.texel_charts) == 0 and len(a.seam_crossings) == 0
    assert a.seam_crossings.dtype.itemsize == 32 and a.gutter.dtype.itemsize == 8


def test_seam_map_arrays(folded):
    a = folded
    assert a.texel_charts.shape == (len(a.texels),) and a.texel_charts.max() == 3
    g = a.seam_crossings
    assert len(g) > 0 and g.dtype == machtex.SEAM_CROSSING_DTYPE
    assert np.allclose(np.hypot(g["rotation"][:, 0], g["rotation"][:, 1]), 1, atol=1e-4)
    key = np.stack([g["chart"], g["y"], g["x"]]).astype(np.int64)
    order = np.lexsort(key[::-1])
    assert np.array_equal(order, np.arange(len(g)))  # sorted by (chart, y, x)
    assert len(a.gutter) > 0 and a.gutter["source"].max() < len(a.texels)


def test_views_are_read_only_and_zero_copy(quick_demo):
    a = quick_demo["asset"]
    for name in ("texels", "samples", "sample_offsets", "positions", "uvs", "indices"):
        x, y = getattr(a, name), getattr(a, name)
        assert not x.flags.writeable, name
        assert x.ctypes.data == y.ctypes.data, name  # the same bytes: the file's, not a copy
        with pytest.raises(ValueError):
            x.flags.writeable = True
    with pytest.raises(ValueError):
        a.texels["flags"][0] = 1
    # The views keep the asset alive.
    texels = machtex.Asset.read(quick_demo["asset_path"]).texels
    import gc
    gc.collect()
    assert texels["texel"][-1] > 0


def test_decoded_samples_follow_the_srgb8_rule(quick_demo):
    a = quick_demo["asset"]
    t_n, t_m, w = a.decode_samples(0, 5000)
    raw = a.samples[:5000]

    def lin(code):
        c = code / 255.0
        return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)

    assert np.allclose(t_n, lin(raw["t_n"].astype(np.float64)), atol=1e-6)
    assert np.allclose(t_n + t_m, lin(raw["t_n"].astype(np.float64) + raw["t_m"]), atol=1e-6)
    assert np.allclose(w, raw["weight"] / 255.0)
    with pytest.raises(machtex.Error, match="not within"):
        a.decode_samples(0, len(a.samples) + 1)


def test_record_image_and_texel_xy_agree(quick_demo):
    a = quick_demo["asset"]
    image, xy = a.record_image(), a.texel_xy()
    assert image.shape == a.atlas_shape
    assert np.array_equal(image[xy[:, 1], xy[:, 0]], np.arange(len(a.texels)))
    assert (image >= 0).sum() == len(a.texels)
    n = a.normals()
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-3) and np.allclose(n[:, 1], -1, atol=1e-3)  # facing -y


def test_cameras_and_camera_files(quick_demo, tmp_path):
    a = quick_demo["asset"]
    assert [c.name for c in a.cameras] == [f"photo_{i:02d}" for i in range(6)]
    c = a.cameras[0]
    assert c.R.shape == (3, 3) and np.allclose(c.R @ c.R.T, np.eye(3), atol=1e-9)
    centre = c.center()
    pixels, depth = c.project(np.array([[0.0, 0.0, 4.0], centre - 5 * c.forward()]))
    assert np.all(np.isfinite(pixels[0])) and depth[0] > 0 and np.isnan(depth[1])  # behind the camera
    path = tmp_path / "cameras.json"
    machtex.write_cameras(str(path), a.cameras)
    back = machtex.read_cameras(str(path))
    assert [b.name for b in back] == [c.name for c in a.cameras] and np.allclose(back[3].R, a.cameras[3].R)


def cli_error(*args):
    r = subprocess.run([tool(), *args], capture_output=True, text=True)
    assert r.returncode != 0
    line = r.stderr.strip().splitlines()[-1]
    prefix = "machtex " + args[0] + ": "
    assert line.startswith(prefix), line
    return line[len(prefix):]


def test_bad_files_raise_the_cli_messages(quick_demo, tmp_path):
    data = bytearray(open(quick_demo["asset_path"], "rb").read())
    cases = {}
    corrupt = bytearray(data)
    corrupt[len(corrupt) // 2] ^= 0xFF
    cases["corrupt"] = corrupt
    cases["truncated"] = data[: len(data) // 3]
    cases["not-an-asset"] = b"P6\n1 1\n255\n\x00\x00\x00" + bytes(100)
    newer = bytearray(data)
    newer[8] = 99  # the version field (its header checksum then fails first: still an error)
    cases["newer"] = newer
    for name, content in cases.items():
        path = tmp_path / (name + ".mtex")
        path.write_bytes(bytes(content))
        with pytest.raises(machtex.Error) as e:
            machtex.Asset.read(str(path))
        assert str(e.value) == cli_error("info", str(path)), name
        assert "\n" not in str(e.value)
        with pytest.raises(machtex.Error):
            machtex.Asset.parse(bytes(content), str(path))
    with pytest.raises(machtex.Error, match="no such file"):
        machtex.Asset.read(str(tmp_path / "missing.mtex"))
    with pytest.raises(machtex.Error, match="checksum"):
        machtex.Asset.read(str(tmp_path / "corrupt.mtex"))
