#!/usr/bin/env bash
# The pip package end to end (CTest python_pip_install): into a fresh venv (--system-site-packages:
# Debian's numpy, setuptools and wheel; nothing is fetched), reusing the CTest build
# (MACHTEX_BUILD_DIR), then from outside the repository: the module imports, its version is the
# project's, it reads an asset, and the tools are next to it; then pytest from the repository
# root with the venv's interpreter and no environment.
#   pip_install_test.sh ROOT BUILD PYTHON ASSET SCRATCH
set -euo pipefail
root=$1 build=$2 python=$3 asset=$4 scratch=$5
rm -rf "$scratch"
mkdir -p "$scratch"
"$python" -m venv --system-site-packages "$scratch/venv"
if ! MACHTEX_BUILD_DIR="$build" "$scratch/venv/bin/pip" install --no-build-isolation --no-index "$root/python" \
    > "$scratch/pip.log" 2>&1; then
  tail -20 "$scratch/pip.log" >&2
  exit 1
fi
version=$(sed -n 's/^project(machtex VERSION \([0-9.]*\).*/\1/p' "$root/CMakeLists.txt")
cd "$scratch"
env -i PATH=/usr/bin:/bin HOME="$scratch" "$scratch/venv/bin/python" - "$asset" "$version" <<'PY'
import sys
import machtex
asset, version = sys.argv[1], sys.argv[2]
assert machtex.__version__ == version, (machtex.__version__, version)
assert machtex.__file__.startswith(sys.prefix), machtex.__file__
a = machtex.Asset.read(asset)
assert len(a.texels) > 0
for name in ("machtex", "machtex-play"):
    assert machtex.tool_path(name).startswith(sys.prefix), machtex.tool_path(name)
print(f"machtex {machtex.__version__} from {machtex.__file__}: {len(a.texels)} texel records in {asset}")
PY
cd "$root"
env -i PATH=/usr/bin:/bin HOME="$scratch" "$scratch/venv/bin/python" -m pytest -q --basetemp="$scratch/pytest"
