"""The seam strategies side by side on the demo's path, measured by machtex.experiment (the demo's
own harness): fdi, the built-in fdi+smooth and fdi+cut, smooth.py's numpy fdi+smooth and the
bilateral label smoothing of bilateral.py. Prints the demo's table (README "The demo").

    PYTHONPATH=build/python python3 python/examples/compare.py DEMO_DIR [--truth files] [--modes fdi,fdi+bilateral]

DEMO_DIR is what `machtex demo` wrote. The ground truth is the demo's own (a fresh capture of the
façade at the demo's sizes, float frames, so the built-in rows are the demo report's) or, with
--truth files, the 8-bit frames in DEMO_DIR/capture/path (faster; figures within ~0.1 dB).
"""
import argparse
import pathlib

import machtex
from bilateral import BilateralLabels
from smooth import NumpySmooth

STRATEGIES = [("fdi", None), ("fdi+smooth", "smooth"), ("fdi+cut", "cut"),
              ("fdi+numpy-smooth", NumpySmooth), ("fdi+bilateral", BilateralLabels)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("demo_dir")
    ap.add_argument("--truth", choices=["capture", "files"], default="capture")
    ap.add_argument("--modes", default=",".join(m for m, _ in STRATEGIES),
                    help="comma-separated rows to measure (default: all)")
    args = ap.parse_args()
    d = pathlib.Path(args.demo_dir)
    asset = machtex.Asset.read(str(d / "facade.mtex"))
    if args.truth == "capture":
        capture = machtex.capture("facade")  # the demo's capture (CaptureOptions' defaults)
        cameras, frames = capture.path_cameras, capture.path_frames
    else:
        cameras, frames = str(d / "capture" / "path" / "cameras.json"), None
    print(f"{'path, ulr weights':24}{'mach':>8}{'spurious':>10}{'F1':>8}{'fidelity':>9}{'PSNR':>8}{'SSIM':>8}"
          f"{'popping':>9}{'transition':>11}")
    wanted = args.modes.split(",")
    unknown = set(wanted) - {m for m, _ in STRATEGIES}
    if unknown:
        ap.error(f"unknown modes {sorted(unknown)}")
    for label, strategy in (row for row in STRATEGIES if row[0] in wanted):
        s = strategy() if isinstance(strategy, type) else strategy
        f = machtex.experiment(asset, cameras, frames, strategy=s, mode="fdi")
        assert f["mode"] == label, (f["mode"], label)
        print(f"{label:24}{f['mach_bands_mean']:8.0f}{f['spurious_mach_bands_mean']:10.0f}{f['mach_f1_mean']:8.3f}"
              f"{f['edge_fidelity_mean']:9.3f}{f['psnr_mean']:8.2f}{f['ssim_mean']:8.4f}{f['popping']:9.4f}"
              f"{f['transition_spurious_mean']:11.0f}", flush=True)


if __name__ == "__main__":
    main()
