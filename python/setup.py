"""The machtex Python module as a pip package, built by the project's own CMake build:

    pip install --no-build-isolation ./python

(with Debian's setuptools, wheel and pip: nothing is fetched from a package index). CMake
configures the repository (the folder above this one) in the build's temporary folder, or reuses
MACHTEX_BUILD_DIR when it names a configured build of it, builds the module and the tools
(machtex, machtex-play) and installs them with its `python_package` component: the module at the
top of site-packages, machtex's shared libraries and the tools in machtex.libs/ (where
machtex.tool_path() finds them). The version is the project's one version, CMakeLists.txt's
project(VERSION)."""
import os
import pathlib
import re
import shutil
import subprocess
import sys
import sysconfig

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent


def project_version():
    text = (ROOT / "CMakeLists.txt").read_text()
    found = re.search(r"project\(machtex VERSION ([0-9][0-9.]*)", text)
    if not found:
        sys.exit(f"machtex setup: no project(machtex VERSION ...) in {ROOT / 'CMakeLists.txt'}")
    return found.group(1)


def run(command):
    print("machtex setup: " + " ".join(command), flush=True)
    subprocess.run(command, check=True)


class CMakeBuild(build_ext):
    """Builds the extension with CMake instead of compiling `sources`."""

    def build_extension(self, ext):
        if not shutil.which("cmake"):
            sys.exit("machtex setup: cmake is not installed (bash scripts/install-deps.sh installs it)")
        build = os.environ.get("MACHTEX_BUILD_DIR")
        if build:
            if not (pathlib.Path(build) / "CMakeCache.txt").exists():
                sys.exit(f"machtex setup: MACHTEX_BUILD_DIR={build} is not a configured build of machtex")
        else:
            build = str(pathlib.Path(self.build_temp).resolve() / "cmake")
            generator = ["-G", "Ninja"] if shutil.which("ninja") else []
            run(["cmake", "-S", str(ROOT), "-B", build, *generator, "-DCMAKE_BUILD_TYPE=Release",
                 "-DMACHTEX_REQUIRE_PYTHON=ON", f"-DMACHTEX_PYTHON={sys.executable}",
                 "-DMACHTEX_BUILD_TESTS=OFF", "-DMACHTEX_BUILD_BENCHMARKS=OFF"])
        run(["cmake", "--build", build, "--target", "machtex_python", "machtex", "machtex-play"])
        site = pathlib.Path(self.get_ext_fullpath(ext.name)).resolve().parent
        run(["cmake", "--install", build, "--component", "python_package", "--prefix", str(site)])
        module = site / ("machtex" + sysconfig.get_config_var("EXT_SUFFIX"))
        if not module.exists():
            sys.exit(f"machtex setup: the build made no {module.name}: it builds the module for another "
                     f"Python than {sys.executable} (configure it with -DMACHTEX_PYTHON={sys.executable})")


setup(
    name="machtex",
    version=project_version(),
    description="Texture-space view-dependent texture mapping with frequency-dependent interpolation: "
                "the runtime, the metrics and the evaluation harness in Python",
    python_requires=">=3.9",
    install_requires=["numpy"],
    ext_modules=[Extension("machtex", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
