"""Zero-copy: reading an asset from Python costs its file's bytes once (the runtime's reader holds
them, as in the C++ tools); the numpy views of every chunk, each byte read, add at most 10% of the
file size to peak RSS (bench.py measures it; README "Python")."""
import os
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from bench import measure_rss  # noqa: E402


# Under AddressSanitizer (MACHTEX_SANITIZE: libasan preloaded) every allocation also costs 1/8 of
# its size in shadow memory.
SHADOW = 1.125 if "libasan" in os.environ.get("LD_PRELOAD", "") else 1.0


def test_views_add_no_copy(quick_demo):
    m = measure_rss(quick_demo["asset_path"])
    assert m["file_bytes"] > 1 << 20, m
    assert 0.9 <= m["read_fraction"] <= 1.10 * SHADOW, m  # the probe does see the file's bytes arrive
    assert m["views_fraction"] <= 0.10, m
