"""blend_view / blend_t_n with their candidates, the seam-aware filter, the rasteriser, and array
arguments of the wrong shape."""
import numpy as np
import pytest

import machtex


def viewer_of(asset, i=0):
    return asset.cameras[i].center() + np.array([0.3, -0.5, 0.4])


def test_fdi_is_t_n_plus_the_candidates_t_m_cross_faded(small):
    a = small["asset"]
    options = machtex.BlendOptions(mode="fdi", k=2, fdi_width=0.3)
    v = viewer_of(a, 1)
    fdi = machtex.blend_view(a, v, options)
    t_n, cand = machtex.blend_t_n(a, v, options)
    assert cand.dtype == machtex.CANDIDATE_DTYPE and len(cand) == len(a.texels)
    seen = cand["sample"][:, 0] != machtex.NO_SAMPLE
    assert seen.sum() == (t_n.state == machtex.ViewTexture.SEEN).sum() > 0
    w = cand["weight"]
    assert np.allclose(w[seen].sum(1), 1, atol=1e-5) and np.all(w[seen, 0] >= w[seen, 1])
    s = np.clip(0.5 + (w[:, 0] - w[:, 1]) / (2 * 0.3), 0, 1)
    s = np.where(cand["sample"][:, 1] == machtex.NO_SAMPLE, 1, s)
    t_m = s[:, None] * cand["t_m"][:, 0] + (1 - s[:, None]) * cand["t_m"][:, 1]
    xy = a.texel_xy()
    expected = t_n.rgb[xy[:, 1], xy[:, 0]] + t_m
    assert np.allclose(fdi.rgb[xy[seen, 1], xy[seen, 0]], expected[seen], atol=1e-5)
    assert machtex.fdi_share(0.7, 0.3, 0.3) == pytest.approx(float(np.clip(0.5 + 0.4 / 0.6, 0, 1)))


def test_modes_agree_where_the_rules_say(small):
    a = small["asset"]
    v = viewer_of(a, 2)
    # With k = 1 fdi == linear == nearest (runtime/blend.h).
    near, lin, fdi = (machtex.blend_view(a, v, machtex.BlendOptions(mode=m, k=1)) for m in ("nearest", "linear", "fdi"))
    assert np.allclose(near.rgb, lin.rgb, atol=1e-6) and np.allclose(fdi.rgb, lin.rgb, atol=1e-6)
    w = machtex.fitness_weights(np.array([0.01, 0.02, 0.5], np.float32))
    assert w.sum() == pytest.approx(1) and w[2] == 0


def test_seam_filter_through_the_seam_map(folded):
    nb = machtex.SeamNeighbourhood(folded)
    assert nb.has_seam_map and (nb.width, nb.height) == (folded.atlas_width, folded.atlas_height)
    charts = nb.chart_image()
    on = charts != 0xFFFFFFFF
    assert on.sum() == len(folded.texels)
    constant = np.full(folded.atlas_shape + (3,), 0.25, np.float32)
    box = np.full((5, 5), 1 / 25, np.float32)
    out = machtex.seam_filter(nb, constant, box)
    assert out.shape == constant.shape and np.allclose(out[on], 0.25, atol=1e-6)
    # A kernel that reads only the next texel (right, or below): inside a chart that texel; at a
    # chart's border, where the seam map continues the surface, a texel of the next chart.
    index = np.arange(charts.size, dtype=np.float32).reshape(charts.shape)
    borders = seams = 0
    for axis in (0, 1):
        step = np.zeros((3, 3), np.float32)
        step[(2, 1) if axis == 0 else (1, 2)] = 1
        shifted = machtex.seam_filter(nb, index, step, missing="centre")
        here = [slice(None), slice(None)]
        here[axis] = slice(None, -1)
        there = [slice(None), slice(None)]
        there[axis] = slice(1, None)
        here, there = tuple(here), tuple(there)
        inside = on[here] & on[there] & (charts[here] == charts[there])
        assert np.array_equal(shifted[here][inside], index[there][inside])
        border = on[here] & (charts[there] != charts[here])
        borders += border.sum()
        seams += (shifted[here][border] != index[here][border]).sum()  # not its own value: a crossing
    assert 0 < seams < borders  # some borders are seams, some open
    lap = np.array([[0, 1, 0], [1, -4, 1], [0, 1, 0]], np.float32)
    assert np.allclose(machtex.seam_filter(nb, constant[..., 0], lap, missing="centre")[on], 0, atol=1e-6)
    blurred = machtex.seam_gaussian_blur(nb, constant, 1.5)
    assert np.allclose(blurred[on], 0.25, atol=1e-6)
    first, texel, offset = nb.taps(folded, 3.0)
    assert first[-1] == len(texel) == len(offset) and np.all(np.abs(offset) <= 3)
    assert np.all((offset.astype(int) ** 2).sum(1) <= 9)


def test_the_rasteriser_draws_the_playbacks_frame(small):
    a = small["asset"]
    cam = small["capture"].path_cameras[1]
    options = machtex.PlaybackOptions(holes="flag")
    tex = machtex.blend_view(a, cam.center(), options.blend)
    frame = machtex.render_view(a, tex, cam)
    pb = machtex.Playback(a, options)
    ref = pb.render(cam)
    assert frame.color.shape == (cam.height, cam.width, 3)
    assert np.array_equal(frame.color, ref.color) and np.array_equal(frame.coverage, ref.coverage)
    assert frame.coverage.dtype == bool and frame.coverage.sum() > 0
    assert np.all(np.isinf(frame.depth[~frame.proxy]))
    # A texture of one's own: edit the copy, render it.
    mine = machtex.ViewTexture(np.zeros_like(tex.rgb) + 0.5, tex.state)
    grey = machtex.render_view(a, mine, cam)
    assert np.allclose(grey.color[grey.coverage], 0.5, atol=1e-6)


def test_wrong_shapes_and_options_raise(small):
    a = small["asset"]
    tex = machtex.blend_view(a, viewer_of(a))
    cam = small["capture"].path_cameras[0]
    with pytest.raises(machtex.Error, match="atlas"):
        machtex.render_view(a, machtex.ViewTexture(np.zeros((4, 5, 3), np.float32)), cam)
    with pytest.raises(machtex.Error, match="channel"):
        machtex.ViewTexture(np.zeros((4, 5), np.float32))
    with pytest.raises(machtex.Error, match="state"):
        machtex.ViewTexture(np.zeros((4, 5, 3)), np.zeros((5, 4)))
    nb = machtex.SeamNeighbourhood(a)
    with pytest.raises(machtex.Error, match="odd"):
        machtex.seam_filter(nb, tex.rgb, np.ones((2, 2)))
    with pytest.raises(machtex.Error, match="atlas"):
        machtex.seam_filter(nb, np.zeros((3, 3)), np.ones((3, 3)))
    with pytest.raises(machtex.Error, match="3 numbers"):
        machtex.blend_view(a, [1, 2])
    with pytest.raises(machtex.Error, match="finite"):
        machtex.blend_view(a, [1, np.nan, 2])
    with pytest.raises(machtex.Error, match="mode must be one of nearest, linear, fdi, fdi-paper, not 'fdx'"):
        machtex.BlendOptions(mode="fdx")
    with pytest.raises(machtex.Error, match="k must be between 1 and 16"):
        machtex.BlendOptions(k=0)
    with pytest.raises(machtex.Error, match="needs mode fdi"):
        machtex.PlaybackOptions(blend=machtex.BlendOptions(mode="linear"), seams=machtex.SeamOptions(strategy="smooth"))
    with pytest.raises(machtex.Error, match="fade_views"):
        machtex.TemporalOptions(fade_views=0)
    bad = machtex.Camera()
    with pytest.raises(machtex.Error):
        machtex.render_view(a, tex, bad)
    with pytest.raises(machtex.Error, match="differ in size"):
        machtex.psnr(np.zeros((4, 4, 3)), np.zeros((4, 5, 3)))
