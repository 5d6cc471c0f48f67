"""The command line: contract of `tether-sim cable`, and its errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tether_sim.cli import main


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "tether_sim.cli", *args], capture_output=True, text=True, timeout=300, check=False
    )


def test_static_cable_json() -> None:
    result = _run("cable", "--top", "500", "835", "--wind", "0", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    for key in ("tension_top_N", "tension_ground_N", "tether_angle_top_deg", "tether_angle_ground_deg"):
        assert isinstance(summary[key], float)
    # no wind: the anchor carries the top's vertical load less the tether weight (2.88 kN)
    assert summary["tension_top_N"] > summary["tension_ground_N"]
    assert 0.0 < summary["tether_angle_ground_deg"] < summary["tether_angle_top_deg"] < 90.0


def test_heave_run_json(capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["cable", "--top", "300", "900", "--wind", "20", "--heave", "2", "10", "--duration", "5", "--json"])
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    for end in ("tension_top", "tension_ground"):
        stats = summary[end]
        assert stats["min"] <= stats["mean"] <= stats["max"] and stats["std"] > 0.0
    assert 0.0 <= summary["top_position_error_max_m"] < 0.05
    # the static shape heads the output, the run starts from it
    assert summary["tension_top"]["min"] < summary["tension_top_N"] < summary["tension_top"]["max"]


@pytest.mark.parametrize(
    ("args", "status", "fragment"),
    [
        (["cable", "--top", "300"], 2, "--top: expected 2 arguments"),
        (["cable", "--top", "300", "abc"], 2, "'abc' is not a number"),
        (["cable", "--top", "300", "-5"], 2, "the top must be above the anchor"),
        (["cable", "--top", "300", "900", "--wind", "-3"], 2, "expected a wind speed in [0, 80] m/s"),
        (["cable", "--top", "300", "900", "--duration", "5"], 2, "--duration needs --heave"),
        (["cable", "--top", "300", "900", "--heave", "2", "10"], 2, "need --duration"),
        (["cable", "--top", "300", "900", "--heave", "2", "-1", "--duration", "5"], 2, "period"),
        (["cable", "--top", "300", "900", "--set", "tether.nodes=2"], 2, "tether.nodes = 2: expected an integer"),
        (["cable", "--top", "300", "900", "--set", "tether.nodez=20"], 2, "tether.nodez: unknown parameter"),
        (["cable", "--top", "300", "900", "--config", "/nonexistent.yaml"], 2, "cannot read parameter file"),
        (["cable", "--top", "300", "1900"], 1, "out of reach"),
        (["bogus"], 2, "invalid choice"),
    ],
)
def test_bad_arguments_exit_nonzero_with_one_line(args: list[str], status: int, fragment: str) -> None:
    result = _run(*args)
    assert result.returncode == status, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert fragment in lines[-1]
    assert "Traceback" not in result.stderr


def test_help_explains_every_command() -> None:
    result = _run("--help")
    assert result.returncode == 0
    assert "cable" in result.stdout and "params" in result.stdout
    cable = _run("cable", "--help")
    for word in ("--top", "--heave", "--surge", "--duration", "--set", "--config", "top_position_error_max_m"):
        assert word in cable.stdout
