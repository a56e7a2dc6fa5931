"""Running the ``dribble`` command as a user would, from the tests."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

#: The repository root (the tests run the command from there).
REPO = Path(__file__).resolve().parents[1]


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``dribble`` as a user would (a subprocess), from the repository root."""
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "cli.main", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)
