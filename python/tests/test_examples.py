"""Every script of examples/python runs (as a user would run it)."""

import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLES = ROOT / "examples" / "python"


@pytest.mark.parametrize("script, args", [
    ("piazzi_visioli.py", []),
    ("jetto_orsini_romagnoli.py", []),
    ("deluca_panzieri_ulivi.py", ["fft"]),
    ("sweep_dask.py", ["100"]),
])
def test_example_runs(script, args):
    r = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip()
    if script == "sweep_dask.py":
        assert "same percentiles as the serial run: True" in r.stdout
