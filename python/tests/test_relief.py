"""Relief from Python: a bake with relief's heights and self-check figures, the parallax march
(ReliefField.march) and a blend through its remap, and bad relief options."""
import numpy as np
import pytest

import machtex


@pytest.fixture(scope="module")
def relief(quick_capture, tmp_path_factory):
    path = tmp_path_factory.mktemp("relief") / "relief.mtex"
    return machtex.bake(quick_capture, str(path), relief=True)


def test_heights_and_the_self_checks_figures(relief):
    a = relief
    assert a.has_relief
    h, pages = a.heights, a.relief_pages
    assert h.dtype == np.float32 and h.shape == (len(a.texels),)
    assert pages.shape == (a.pages, 3)
    h_min, h_max, rng = pages[0]
    assert h.min() == pytest.approx(h_min) and h.max() == pytest.approx(h_max)
    assert np.all(np.abs(h) <= rng) and np.count_nonzero(h) > 0
    o = a.bake_options
    assert o["relief"] == "auto"
    assert 0 < int(o["relief.kept_regions"]) <= int(o["relief.regions"])
    assert float(o["relief.heldout_rms_kept"]) < float(o["relief.heldout_rms_proxy"])


def test_the_march_moves_records_and_the_blend_follows_it(relief):
    a = relief
    field = machtex.ReliefField(a)
    assert field.has_relief and 0 < field.active_count <= len(a.texels)
    viewer = a.cameras[0].center() + np.array([1.0, 0.5, 0.8])
    remap = field.march(viewer)
    src, pos = remap.source, remap.position
    assert src.shape == (len(a.texels),) and pos.shape == (len(a.texels), 3)
    assert remap.moved == int(np.count_nonzero(src != np.arange(len(a.texels)))) > 0
    # Every record shows its source's displaced point.
    n = a.normals()
    expected = a.texels["position"][src] + a.heights[src, None] * n[src]
    assert np.allclose(pos, expected, atol=1e-5)
    plain = machtex.blend_view(a, viewer)
    marched = machtex.blend_view(a, viewer, relief=remap)
    assert not np.array_equal(plain.rgb, marched.rgb)
    # Relief off: every record is its own source.
    off = field.march(viewer, machtex.ReliefOptions(enabled=False))
    assert off.moved == 0 and np.array_equal(off.source, np.arange(len(a.texels)))
    opts = machtex.PlaybackOptions(relief=machtex.ReliefOptions(enabled=False))
    assert opts.relief.enabled is False


def test_a_field_without_heights_is_the_identity(small):
    field = machtex.ReliefField(small["asset"])
    assert not field.has_relief
    remap = field.march(small["asset"].cameras[0].center())
    assert remap.moved == 0


def test_bad_relief_options_and_remaps_raise(relief, small):
    for bad in (dict(max_steps=0), dict(refine_steps=17), dict(min_cos=0.0), dict(fade_start=30.0, fade_end=20.0)):
        with pytest.raises(machtex.Error, match="relief"):
            machtex.ReliefOptions(**bad)
    remap = machtex.ReliefField(relief).march(relief.cameras[0].center())
    with pytest.raises(machtex.Error, match="another asset"):
        machtex.blend_view(small["asset"], small["asset"].cameras[0].center(), relief=remap)
