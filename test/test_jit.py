"""The compiled step is the plain-Python step: ``TETHER_SIM_JIT=0`` runs the very same functions uncompiled.

numba compiles the model's functions as written, but it types them itself (integer and float arithmetic,
array indexing, overflow): a construct that means one thing in Python and another once compiled would make
the shipped, compiled product differ from the code a reader reads and a debugger steps through. A short
coupled turbulence run in each (3 s, sigma 2.5 m/s, so the hull, the tether and the wind all move) must give
the same summary.

Tolerance: the compiled code may reassociate and contract floating-point operations (fast-math: ``reassoc``,
``contract``, tether_sim/jit.py), which changes results at round-off (1e-16 relative per operation); the
Newton solves of the step carry that through a Jacobian whose condition number stays below about 1e6 here, so
the states agree to about 1e-10; 1e-9 relative (and 1e-9 in the figure's own unit near zero) allows that and
nothing a real difference would give.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest


def _turbulence_summary(tmp_path: Path, jit: bool) -> dict[str, object]:
    out = tmp_path / ("jit" if jit else "python")
    env = {**os.environ, "TETHER_SIM_JIT": "1" if jit else "0"}
    done = subprocess.run([sys.executable, "-m", "tether_sim.cli", "turbulence", "--duration", "3", "--sigma", "2.5",
                           "--out", str(out)], capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "summary.json").read_text())


def test_the_compiled_run_is_the_plain_python_run(tmp_path: Path) -> None:
    compiled, plain = _turbulence_summary(tmp_path, True), _turbulence_summary(tmp_path, False)
    compared = 0
    for key, value in compiled.items():
        if key == "wall_time_s" or isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        other = plain[key]
        assert isinstance(other, (int, float)), key
        if math.isfinite(value):
            assert other == pytest.approx(value, rel=1e-9, abs=1e-9), key
            compared += 1
    # the run moved: the figures compared include the tension's spread and the solver's own counts
    assert compiled["tension_top_std_N"] > 10.0 and compiled["steps"] == plain["steps"] == 30
    assert compiled["newton_iterations"] == plain["newton_iterations"]
    assert compared > 25
