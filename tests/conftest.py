import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
PY = "/usr/bin/python3.11"


def run_cli(*args, check=False, threads=None, env=None):
    """Run a project command with Debian's interpreter; returns CompletedProcess.  ``threads``: YADE's
    OpenMP threads (default: every core, yade_scripts/yade_env.py); 1 where two runs must be bit-identical.
    ``env``: more environment variables."""
    if threads is not None or env:
        env = {**os.environ, **(env or {}), **({"OMP_NUM_THREADS": str(threads)} if threads is not None else {})}
    return subprocess.run([PY, *map(str, args)], cwd=ROOT, capture_output=True, text=True, check=check, env=env)


@pytest.fixture
def cli():
    return run_cli


def pytest_configure(config):
    # the longest tests: tests/run.sh runs them with the rest (CI's 30 min budget); -m "not long" leaves them out
    config.addinivalue_line("markers", "long: minutes each; bash tests/run.sh -m \"not long\" leaves them out")
