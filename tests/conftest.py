import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
PY = "/usr/bin/python3.11"


def run_cli(*args, check=False):
    """Run a project command with Debian's interpreter; returns CompletedProcess."""
    return subprocess.run([PY, *map(str, args)], cwd=ROOT, capture_output=True, text=True, check=check)


@pytest.fixture
def cli():
    return run_cli
