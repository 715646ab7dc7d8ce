"""Zero-copy: reading an asset from Python costs its file's bytes once; the numpy views of every
chunk, each touched, add at most 10% of the file size to peak RSS."""
import json
import subprocess
import sys

import machtex

PROBE = r"""
import json, resource, sys
import numpy as np
import machtex
def peak():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
base = peak()
a = machtex.Asset.read(sys.argv[1])
loaded = peak()
checksum = 0
for name in ("texels", "samples", "sample_offsets", "positions", "uvs", "indices", "texel_charts",
             "seam_crossings", "gutter"):
    x = getattr(a, name)
    if x.size:
        checksum += int(x.view(np.uint8).sum(dtype=np.uint64))  # reads every byte of the view
print(json.dumps({"base": base, "loaded": loaded, "viewed": peak(), "file_bytes": a.file_bytes}))
"""


def measure(path):
    out = subprocess.run([sys.executable, "-c", PROBE, path], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def test_views_add_no_copy(quick_demo):
    m = measure(quick_demo["asset_path"])
    assert m["viewed"] - m["loaded"] <= 0.10 * m["file_bytes"], m
    assert m["loaded"] - m["base"] <= 1.10 * m["file_bytes"], m
