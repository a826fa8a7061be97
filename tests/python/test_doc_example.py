# The Python example of docs/transport.md, run as written against `mvpctl pub --synthetic` on
# the default domain and topic. Those are shared by other tests of the suite, so this one runs
# in a network namespace of its own (nested in scripts/test.sh's).
import os
import subprocess
import sys

import numpy as np
from PIL import Image

from conftest import MVPCTL

HERE = os.path.dirname(os.path.abspath(__file__))


# Catches a documented example that no longer runs (API renamed, wrong argument) or draws
# nothing: the saved plot must hold the coloured skeleton lines.
def test_transport_md_example_plots_skeletons(tmp_path):
    png = str(tmp_path / "example.png")
    script = (
        'ip link set lo up && ip link set lo multicast on || exit 1; '
        '"$MVPCTL" pub --synthetic --quiet --persons 3 --rate 30 & pub=$!; '
        # SIGTERM: a background job of a non-interactive shell ignores SIGINT.
        '"$PY" "$RUNNER" "$PNG" 5; rc=$?; kill -TERM $pub; wait $pub; exit $rc'
    )
    env = dict(os.environ, MVPCTL=MVPCTL, PY=sys.executable, PNG=png,
               RUNNER=os.path.join(HERE, "run_doc_example.py"))
    r = subprocess.run(["unshare", "-n", "bash", "-c", script], env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    pixels = np.asarray(Image.open(png).convert("RGB")).astype(int)
    saturation = pixels.max(axis=2) - pixels.min(axis=2)
    assert (saturation > 80).sum() > 200  # coloured line pixels; axes and panes are grey
