#!/usr/bin/env bash
# Catches an install rule that leaves out a part of the package (an extension module, a .py
# file) or puts it where Python does not look: `cmake --install --component python` into a
# temporary prefix, then the package is imported from there alone (not the build tree) and used.
#
#   install_test.sh BUILD_DIR PYTHON INSTALL_DIR(relative to the prefix)
set -euo pipefail
build="$1" python="$2" rel="$3"
prefix="$(mktemp -d)"
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --component python --prefix "$prefix" > /dev/null
site="$prefix/$rel"
ls "$site"/mvpd/__init__.py "$site"/mvpd/_errors.py "$site"/mvpd/_client.*.so "$site"/mvpd/_files.*.so > /dev/null
env -u PYTHONPATH PYTHONPATH="$site" PYTHONDONTWRITEBYTECODE=1 "$python" - "$site" <<'PY'
import os, sys
import mvpd
site = sys.argv[1]
assert os.path.dirname(mvpd.__file__) == os.path.join(site, "mvpd"), mvpd.__file__
assert mvpd.synthetic_frame(3, 2).joints.shape == (2, 15, 4)
try:
    mvpd.read_recording(os.path.join(site, "none"))
except mvpd.NotFoundError as e:
    assert str(e).endswith(": no such recording directory"), e
else:
    raise AssertionError("no error for a missing recording")
print("installed package imports from", site)
PY
