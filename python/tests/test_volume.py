"""Volume assets from Python: the voxel grid and its index as zero-copy views, each record's voxel,
the records of voxels, and a Playback that draws another mesh of the surface."""
import subprocess

import numpy as np
import pytest

from conftest import machtex, tool


@pytest.fixture(scope="module")
def volume(quick_demo, tmp_path_factory):
    """The quick demo's capture baked into the voxels of its proxy's surface."""
    capture = quick_demo["dir"] / "capture"
    out = tmp_path_factory.mktemp("volume") / "facade-volume.mtex"
    subprocess.run([tool(), "bake", "--proxy", str(capture / "proxy.obj"), "--cameras", str(capture / "cameras.json"),
                    "--texture-space", "volume", "--out", str(out)], check=True, capture_output=True)
    return machtex.Asset.read(str(out))


def test_the_index_is_a_view_and_decodes_every_records_voxel(volume, quick_demo):
    assert volume.is_volume and not quick_demo["asset"].is_volume
    assert quick_demo["asset"].voxel_grid is None and len(quick_demo["asset"].voxel_bricks) == 0
    grid = volume.voxel_grid
    bricks = volume.voxel_bricks
    assert bricks.dtype == machtex.VOXEL_BRICK_DTYPE and bricks.dtype.itemsize == 80
    assert not bricks.flags.writeable and bricks.base is not None
    # Bricks ascending by (z, y, x), their first records the voxel counts before them.
    keys = np.stack([bricks["z"], bricks["y"], bricks["x"]], axis=1)
    assert all(tuple(a) < tuple(b) for a, b in zip(keys[:-1], keys[1:]))
    counts = np.array([sum(bin(int(w)).count("1") for w in occ) for occ in bricks["occupancy"]])
    assert np.array_equal(bricks["first"], np.concatenate([[0], np.cumsum(counts)[:-1]]))
    assert counts.sum() == len(volume.texels)
    coords = volume.voxel_coords()
    assert coords.shape == (len(volume.texels), 3) and coords.dtype == np.int32
    # Each record's surface point lies in its voxel.
    lo = np.asarray(grid["origin"]) + grid["voxel_size"] * coords
    p = volume.texels["position"]
    assert np.all(p >= lo - 1e-5) and np.all(p <= lo + grid["voxel_size"] + 1e-5)
    # And back: the records of those voxels, -1 for one the grid lacks.
    assert np.array_equal(volume.voxel_records(coords), np.arange(len(coords)))
    far = coords.max(axis=0) + 10
    assert volume.voxel_records(far[None, :])[0] == -1


def test_errors_are_one_line(volume, quick_demo):
    with pytest.raises(machtex.Error, match="not a volume asset"):
        quick_demo["asset"].voxel_coords()
    with pytest.raises(machtex.Error, match=r"\(n, 3\)"):
        volume.voxel_records(np.zeros((4, 2), np.int32))
    with pytest.raises(machtex.Error, match="volume_reach"):
        machtex.RenderOptions(volume_reach=-1.0)


def test_playback_draws_another_mesh_of_the_surface(volume, quick_demo):
    asset = quick_demo["asset"]
    cam = volume.cameras[len(volume.cameras) // 2]
    positions, indices = np.asarray(asset.positions, np.float32), np.asarray(asset.indices, np.int64)
    own = machtex.Playback(volume, machtex.PlaybackOptions()).render(cam)
    assert own.coverage.sum() > 0
    # Only the left half of the proxy: the right half of the frame is not drawn.
    x = positions[:, 0]
    mid = 0.5 * (x.min() + x.max())
    half = positions.copy()
    half[:, 0] = np.minimum(half[:, 0], mid)
    left = machtex.Playback(volume, machtex.PlaybackOptions(), mesh=(half, indices)).render(cam)
    assert 0 < left.proxy.sum() < 0.8 * own.proxy.sum()
    # The proxy given as a mesh of one's own draws the asset's own frame.
    same = machtex.Playback(volume, machtex.PlaybackOptions(), mesh=(positions, indices)).render(cam)
    assert np.array_equal(same.proxy, own.proxy)
    assert np.abs(np.asarray(same.color) - np.asarray(own.color)).max() < 1e-6
    with pytest.raises(machtex.Error, match="only a volume asset plays on another mesh"):
        machtex.Playback(asset, machtex.PlaybackOptions(), mesh=(positions, indices))
    with pytest.raises(machtex.Error, match="names no position"):
        machtex.Playback(volume, machtex.PlaybackOptions(), mesh=(positions, indices + len(positions)))
    smooth = machtex.Playback(volume, machtex.PlaybackOptions(seams=machtex.SeamOptions(strategy="smooth"))).render(cam)
    assert np.array_equal(smooth.proxy, own.proxy)
