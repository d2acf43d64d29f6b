"""examples/robot_loop.py drives the whole factory mission against a daemon and reaches the goal."""

from __future__ import annotations

import pathlib
import subprocess
import sys

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "robot_loop.py"


def test_robot_loop_reaches_the_goal_on_factory(daemon):
    out = subprocess.run(
        [sys.executable, str(EXAMPLE), "--prefix", daemon.prefix, "--every", "20"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = out.stdout.strip().splitlines()
    assert out.returncode == 0, f"exit {out.returncode}\n{out.stdout}\n{out.stderr}"
    assert lines and lines[-1].startswith("goal reached:"), out.stdout
    assert " 0 flagged, 0 missed" in lines[-1], lines[-1]
    print(lines[-1])
