"""The Python module's two measured figures (docs/benchmarks.md "The Python module"), each against
its baseline in the same run:

- strategy overhead: the playback's blend time per view (strategy and hole fill included) with a
  Python SeamStrategy that returns the built-in smooth's answer (the cost of the strategy
  interface and its arrays, nothing else), and with examples/smooth.py's numpy re-implementation,
  against the C++ smooth strategy, over the demo's path played `--repeats` times, the playbacks
  taking turns view by view: wall time (the playback's own timer) and the process's CPU time
  (all threads; steadier on a shared machine), medians over the views;
- zero-copy: peak RSS of a fresh interpreter before and after Asset.read of the asset (the
  runtime's reader holds the file's bytes once, as in the C++ tools), and after reading every
  byte of every numpy view, against the asset file's size.

    PYTHONPATH=build/python python3 python/bench.py DEMO_DIR [--repeats 3] [--views N] [--json]

DEMO_DIR is what `machtex demo` wrote (facade.mtex, capture/path/cameras.json).
"""
import argparse
import ctypes
import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent / "examples"))

import machtex  # noqa: E402
from smooth import NumpySmooth  # noqa: E402


class BuiltinAnswer(machtex.SeamStrategy):
    """A Python strategy answering with the built-in smooth's (t_m, cameras) arrays."""

    def __init__(self):
        super().__init__()
        self.inner = machtex.BuiltinSeams("smooth")
        self.name, self.t_n_cameras = "python-smooth", self.inner.t_n_cameras

    def prepare(self, asset, neighbourhood):
        self.inner.prepare(asset, neighbourhood)

    def choose(self, view):
        return self.inner.choose(view)

    def reset(self):
        self.inner.reset()


# Peak RSS since the probe's last reset: VmHWM after writing 5 to /proc/self/clear_refs (Linux),
# so that the interpreter's and the libraries' start-up peak does not hide the asset's bytes.
RSS_PROBE = r"""
import json, re, sys
import numpy as np
import machtex
def peak():
    return int(re.search(r"VmHWM:\s+(\d+) kB", open("/proc/self/status").read()).group(1)) * 1024
def resident(kind):
    return int(re.search(kind + r":\s+(\d+) kB", open("/proc/self/status").read()).group(1)) * 1024
def reset_peak():
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
reset_peak()
base = peak()
a = machtex.Asset.read(sys.argv[1])
loaded = peak()
anon, mapped = resident("RssAnon"), resident("RssFile")
for name in ("texels", "samples", "sample_offsets", "positions", "uvs", "indices", "texel_charts",
             "seam_crossings", "gutter"):
    x = getattr(a, name)
    if x.size:
        x.view(np.uint8).sum(dtype=np.uint64)  # reads every byte of the view
print(json.dumps({"base": base, "loaded": loaded, "viewed": peak(), "file_bytes": a.file_bytes,
                  "viewed_anon": resident("RssAnon") - anon, "viewed_file": resident("RssFile") - mapped}))
"""


def measure_rss(asset_path):
    """Peak RSS of a fresh interpreter before and after Asset.read and after reading every view."""
    # The probe imports the module this process imported (installed, or the build tree's).
    where = os.path.dirname(machtex.__file__)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (where, os.environ.get("PYTHONPATH")) if p))
    out = subprocess.run([sys.executable, "-c", RSS_PROBE, asset_path], check=True, capture_output=True, text=True,
                         env=env)
    m = json.loads(out.stdout)
    m["read_fraction"] = (m["loaded"] - m["base"]) / m["file_bytes"]
    m["views_fraction"] = (m["viewed"] - m["loaded"]) / m["file_bytes"]
    # The views read the mapped file: its pages arrive as page cache shared with the kernel (file
    # RSS, dropped under memory pressure), not as a copy (anonymous RSS).
    m["views_anon_fraction"] = m["viewed_anon"] / m["file_bytes"]
    m["views_file_fraction"] = m["viewed_file"] / m["file_bytes"]
    return m


def keep_freed_memory():
    """As the machtex tools do (bake/cli/main.cpp): freed memory stays in the process, so that the
    large temporary arrays of a numpy strategy do not take fresh pages from the kernel every view
    (this VM charges ~11 us a page). Applies to every strategy measured here alike."""
    libc = ctypes.CDLL(None)
    m_trim_threshold, m_mmap_max = -1, -4
    libc.mallopt(m_mmap_max, 0)
    libc.mallopt(m_trim_threshold, ctypes.c_int(2**31 - 1))


def measure_overhead(asset, cameras, repeats):
    strategies = {"cpp-smooth": "smooth", "python-smooth": BuiltinAnswer(), "numpy-smooth": NumpySmooth()}
    plays = {name: machtex.Playback(asset, machtex.PlaybackOptions(), strategy=s) for name, s in strategies.items()}
    names = list(plays)
    per_view = {name: [] for name in names}
    cpu = {name: [] for name in names}  # process CPU time (all threads) per view
    same = True
    for r in range(repeats):
        for p in plays.values():
            p.reset()
        for i, cam in enumerate(cameras):
            order = names[(i + r) % len(names):] + names[:(i + r) % len(names)]  # take turns
            textures = {}
            for name in order:
                before, cpu_before = plays[name].timings["blend_seconds"], time.process_time()
                textures[name] = plays[name].blend(cam)
                per_view[name].append(plays[name].timings["blend_seconds"] - before)
                cpu[name].append(time.process_time() - cpu_before)
            same &= textures["python-smooth"].rgb.tobytes() == textures["cpp-smooth"].rgb.tobytes()
    base, cpu_base = float(np.median(per_view["cpp-smooth"])), float(np.median(cpu["cpp-smooth"]))
    figures = {name: {"median_ms": 1e3 * float(np.median(t)), "mean_ms": 1e3 * float(np.mean(t)),
                      "ratio": float(np.median(t)) / base, "cpu_median_ms": 1e3 * float(np.median(cpu[name])),
                      "cpu_ratio": float(np.median(cpu[name])) / cpu_base} for name, t in per_view.items()}
    return {"views": len(cameras) * repeats, "python_smooth_identical": bool(same), "strategies": figures}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("demo_dir")
    ap.add_argument("--repeats", type=int, default=3, help="times the path is played (default 3)")
    ap.add_argument("--views", type=int, default=0, help="play the path's first VIEWS cameras only (0 = all)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = ap.parse_args()
    d = pathlib.Path(args.demo_dir)
    keep_freed_memory()
    asset_path = str(d / "facade.mtex")
    asset = machtex.Asset.read(asset_path)
    cameras = machtex.read_cameras(str(d / "capture" / "path" / "cameras.json"))
    if args.views > 0:
        cameras = cameras[:args.views]
    result = {"asset": asset_path, "atlas": [asset.atlas_width, asset.atlas_height], "records": len(asset.texels),
              "threads": machtex.threads(), "overhead": measure_overhead(asset, cameras, args.repeats),
              "rss": measure_rss(asset_path)}
    if args.json:
        print(json.dumps(result, indent=1))
        return
    o, m = result["overhead"], result["rss"]
    print(f"{asset_path}: atlas {result['atlas'][0]}x{result['atlas'][1]}, {result['records']} records, "
          f"{result['threads']} threads, {o['views']} views each")
    print(f"{'strategy':16}{'median ms':>10}{'mean ms':>10}{'x C++':>8}{'CPU ms':>10}{'x C++':>8}")
    for name, f in o["strategies"].items():
        print(f"{name:16}{f['median_ms']:10.1f}{f['mean_ms']:10.1f}{f['ratio']:8.2f}"
              f"{f['cpu_median_ms']:10.1f}{f['cpu_ratio']:8.2f}")
    print(f"python-smooth textures identical to the C++ strategy's: {o['python_smooth_identical']}")
    mb = 1 / 2**20
    print(f"Asset.read: file {m['file_bytes'] * mb:.1f} MiB; peak RSS +{(m['loaded'] - m['base']) * mb:.1f} MiB "
          f"({100 * m['read_fraction']:.1f}% of the file) on read; reading every view then adds "
          f"{100 * m['views_anon_fraction']:.2f}% anonymous and {100 * m['views_file_fraction']:.1f}% mapped file pages")


if __name__ == "__main__":
    main()
