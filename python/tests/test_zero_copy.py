"""Zero-copy: Asset.read maps the file and checks it in one streaming pass, adding at most 10% of
the file's size to peak RSS; the numpy views of every chunk, each byte read, bring the file's pages
in as mapped page cache, never as a copy (bench.py measures it: docs/benchmarks.md "The Python
module")."""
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
    # A tenth of the file, plus what does not grow with it: the module's objects, and the few MiB
    # of page cache the kernel maps ahead of each array the checking pass walks (the quick asset is
    # only ~7 MiB; the demo's 91 MiB asset measures 6.7%, docs/benchmarks.md).
    assert m["loaded"] - m["base"] <= (0.10 * m["file_bytes"] + (8 << 20)) * SHADOW, m
    assert m["views_anon_fraction"] <= 0.02, m  # no copy of what the views read
    assert m["views_file_fraction"] >= 0.5, m  # the probe does see the file's pages arrive
