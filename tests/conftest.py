import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"


def run_cli(*args, cwd=None):
    """Run the installed `samara` command as a user would."""
    exe = Path(sys.executable).with_name("samara")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "samara_nlp"]
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True, cwd=cwd or ROOT, env=env,
                          timeout=600)


@pytest.fixture
def cli():
    return run_cli
