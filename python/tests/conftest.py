"""Fixtures of the machtex Python tests (CTest runs them: label python).

`pytest` from the repository root runs them (pytest.ini there), with the machtex module the
interpreter imports: the one pip installed (pip install --no-build-isolation ./python), else the
build tree's (build/python, or $MACHTEX_BUILD_DIR/python). The tests that run the machtex tool find
it with machtex.tool_path() (next to the installed module, the build tree, PATH) unless
MACHTEX_TOOL names it, and skip, saying so, when there is none.
Everything runs on small captures so that the suite takes a minute or two on two shared cores.
"""
import importlib
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE.parent / "examples"))


def import_machtex():
    """The installed module, else the build tree's; None when neither imports."""
    try:
        return importlib.import_module("machtex")
    except ImportError:
        pass
    build = pathlib.Path(os.environ.get("MACHTEX_BUILD_DIR", ROOT / "build")) / "python"
    if build.is_dir():
        sys.path.insert(0, str(build))
        try:
            return importlib.import_module("machtex")
        except ImportError:
            pass
    return None


machtex = import_machtex()
MISSING = None if machtex else ("the machtex module is neither installed (pip install --no-build-isolation ./python) "
                                "nor built (build/python)")
if MISSING:
    collect_ignore_glob = ["test_*.py"]


def pytest_report_header(config):
    return f"machtex tests: skipped, {MISSING}" if MISSING else f"machtex {machtex.__version__} from {machtex.__file__}"


# The quick demo's capture (bake/eval/demo.cpp kQuick*): the demo's own figures are reproduced
# from it by machtex.experiment.
QUICK = dict(scene="facade", photos=6, frames=12, photo_size=(320, 240), frame_size=(320, 180), spp=4)
QUICK_MODES = ["nearest", "linear", "fdi", "fdi+smooth", "fdi+cut"]


def tool():
    """The machtex tool: $MACHTEX_TOOL, else machtex.tool_path(); the test skips when there is none."""
    path = os.environ.get("MACHTEX_TOOL") or machtex.tool_path("machtex")
    if not path or not os.path.exists(path):
        pytest.skip("the machtex tool is not found (not next to the module, in the build tree or on PATH; "
                    "MACHTEX_TOOL may name it)")
    return path


@pytest.fixture(scope="session")
def quick_demo(tmp_path_factory):
    """`machtex demo --quick` with the seam strategies: its folder, report and asset."""
    out = tmp_path_factory.mktemp("quick-demo")
    subprocess.run([tool(), "demo", "--quick", "--modes", "fdi+smooth,fdi+cut", "--out", str(out)],
                   check=True, capture_output=True)
    report = json.loads((out / "report.json").read_text())
    return {"dir": out, "report": report, "asset_path": str(out / "facade.mtex"),
            "asset": machtex.Asset.read(str(out / "facade.mtex"))}


@pytest.fixture(scope="session")
def quick_capture():
    """The quick demo's capture, in memory (bit for bit the demo's: its truth frames are floats)."""
    return machtex.capture(**QUICK)


@pytest.fixture(scope="session")
def small(tmp_path_factory):
    """A tiny capture and its bake, for the API tests."""
    cap = machtex.capture("facade", photos=4, frames=3, photo_size=(160, 120), frame_size=(160, 90), spp=1)
    path = tmp_path_factory.mktemp("small") / "small.mtex"
    return {"capture": cap, "asset": machtex.bake(cap, str(path)), "path": str(path)}


@pytest.fixture(scope="session")
def folded(tmp_path_factory, quick_demo):
    """The quick demo's photos baked onto a folded proxy: four charts and a seam map."""
    d = tmp_path_factory.mktemp("folded")
    xs, ys = [-6, -3, 0, 3, 6], [0, -1.5, 0, -1.5, 0]
    lines = [f"v {x} {y} {z}" for x, y in zip(xs, ys) for z in (0, 8)]
    for i in range(4):
        a, b, c, e = 2 * i + 1, 2 * i + 2, 2 * i + 3, 2 * i + 4
        lines += [f"f {a} {c} {e}", f"f {a} {e} {b}"]
    (d / "folded.obj").write_text("\n".join(lines) + "\n")
    subprocess.run([tool(), "bake", "--proxy", str(d / "folded.obj"), "--cameras",
                    str(quick_demo["dir"] / "capture" / "cameras.json"), "--uv", "generate",
                    "--out", str(d / "folded.mtex")], check=True, capture_output=True)
    return machtex.Asset.read(str(d / "folded.mtex"))


def texture_bytes(texture):
    return texture.rgb.tobytes() + texture.state.tobytes() + texture.t_m_camera.tobytes()
