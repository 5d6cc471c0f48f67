"""The README's snippets: every fenced block is named and run by a test; the ROS-free ones run here.

The ROS snippets run against real nodes in test_ros_cli.py (the shell ones, the rclpy services),
test_ros_suite.py (the ground station) and test_ros_winch.py (the minimal controller).
"""

from __future__ import annotations

import csv
import json
import re
import subprocess
from pathlib import Path

import pytest
from readme_snippets import DOCUMENTS, ROOT, blocks, snippet, workdir

from tether_sim.params import load_params

TEST_DIR = Path(__file__).resolve().parent


def test_every_fenced_block_of_the_readme_is_named_and_run_by_a_test() -> None:
    """An unnamed block, a name used twice or a name no test runs would be an untested example."""
    readme = blocks(ROOT / "README.md")
    assert readme, "no fenced blocks found: the snippet syntax changed?"
    unnamed = [b.code.splitlines()[0] for b in readme if not b.name]
    assert not unnamed, f"fenced blocks without a snippet:NAME tag: {unnamed}"
    names = [b.name for path in DOCUMENTS for b in blocks(path) if b.name]
    assert len(names) == len(set(names)), names
    tests = "".join(p.read_text() for p in TEST_DIR.glob("test_*.py"))
    unrun = [name for name in names if f'snippet("{name}")' not in tests]
    assert not unrun, f"snippets no test runs: {unrun}"


def test_the_two_commands_are_the_makefile_s_run_and_test() -> None:
    """`make run` runs the suite and `make test` ruff and pytest with the ROS switch (make -n: what they would run)."""
    commands = [line.split("#")[0].split() for line in snippet("two-commands").splitlines() if line.strip()]
    assert commands == [["make", "run"], ["make", "test"]]
    run = subprocess.run(["make", "-n", "run"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    assert "-m tether_sim_ros.suite --output out/reference_gust.mcap --duration 60" in run
    test = subprocess.run(["make", "-n", "test"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    assert "ruff check ." in test and "TETHER_SIM_REQUIRE_ROS=1" in test and "-m pytest" in test


def _bash(code: str, cwd: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["bash", "-e", "-c", code], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          check=False)


def test_the_command_line_snippet_runs_as_written(tmp_path: Path) -> None:
    """The trim prints its JSON and the reference gust writes its outputs (exit 0 each)."""
    result = _bash(snippet("cli"), workdir(tmp_path), 300)
    assert result.returncode == 0, result.stderr
    trim = json.loads(result.stdout[: result.stdout.index("}") + 1])
    # the tether's top tension balances the hull's net lift at least (B - W) g: a trim in wind pulls harder
    params = load_params()
    assert trim["tension_top_N"] > (params.hull.buoyancy - params.hull.weight) * params.environment.gravity
    assert {"timeseries.csv", "summary.json", "fig2.png"} <= {p.name for p in (tmp_path / "out" / "gust").iterdir()}


def test_the_plant_measurement_gives_the_readme_s_figures(tmp_path: Path) -> None:
    """The winch step of quick start (c): 6891 N at rest, about 970 N more hauling in at 1 m/s, as the README says.

    The README rounds to the newton and says "about 970 N" for the rise 10 s after the step: the bounds
    are the rest tension to 0.5 N (its rounding) and the rise to +-5 % (its "about"). Independently of
    those figures, the sign: hauling in must raise the drum tension (the hull is pulled down through the
    air), and the deployed length at t = 20 s is 980 m less the integral of the commanded speed.
    """
    result = _bash(snippet("measure-the-plant"), workdir(tmp_path), 300)
    assert result.returncode == 0, result.stderr
    rows = {round(float(r["t_s"]), 6): r for r in csv.DictReader((tmp_path / "out/step/timeseries.csv").open())}
    rest, hauling = float(rows[10.0]["tension_ground_N"]), float(rows[20.0]["tension_ground_N"])
    readme = (ROOT / "README.md").read_text()
    stated_rest = float(re.search(r"(\d+) N at the default 980 m", readme).group(1))
    stated_rise = float(re.search(r"Reeling moves it by about (\d+) N per m/s", readme).group(1))
    assert abs(rest - stated_rest) <= 0.5, rest
    assert hauling - rest == pytest.approx(stated_rise, rel=0.05), hauling - rest
    # the profile hauls in 0.05 m over its 0.1 s ramp and 9.9 m after: 970.05 m at t = 20 s for a drive that
    # followed it exactly. The drive lags: reaching 1 m/s at 0.5 m/s^2 (winch.max_acceleration) costs at most
    # 1 m, its first-order lag (winch.time_constant 0.5 s) at most 0.5 m more.
    length = float(rows[20.0]["tether_length_m"])
    assert 970.05 <= length <= 970.05 + 1.0 + 0.5, length


def test_the_rest_tension_snippet_gives_the_readme_s_figures(tmp_path: Path) -> None:
    """The three trims the README quotes, to the newton, and the property it states: a shorter tether pulls harder."""
    result = _bash(snippet("rest-tension"), workdir(tmp_path), 300)
    assert result.returncode == 0, result.stderr
    tensions = [float(v) for v in re.findall(r'"tension_ground_N": ([-\d.e+]+)', result.stdout)]
    assert len(tensions) == 3, result.stdout
    readme = (ROOT / "README.md").read_text()
    stated = re.search(r"(\d+) N at the 300 m minimum\s+\(`winch.min_length`\), (\d+) N at the default 980 m, "
                       r"(\d+) N at the 1200 m maximum", readme)
    assert stated, "the README's rest tensions moved"
    assert [round(t) for t in tensions] == [int(v) for v in stated.groups()]
    assert tensions[0] > tensions[1] > tensions[2]


def _closed_loop(setpoint: float, duration_s: float) -> tuple[float, float, float]:
    """The reference PI law over the Simulation (as winch_controller closes it) from trim, holding ``setpoint``
    (N at the drum) for ``duration_s``: (final length m, final drum tension N, final reel speed m/s)."""
    from tether_sim.simulation import Simulation
    from tether_sim.winch_control import DEFAULT_KI, DEFAULT_KP, TensionController

    simulation = Simulation(load_params())
    telemetry = simulation.telemetry()
    controller = TensionController(setpoint, DEFAULT_KP, DEFAULT_KI, simulation.params.winch.max_speed)
    while simulation.time < duration_s - 1e-9:
        simulation.command_winch(controller.update(telemetry.tension_ground_N, telemetry.time_s))
        telemetry = simulation.advance()
        assert telemetry is not None, simulation.failure
    state = simulation.winch.state
    return state.length_m, telemetry.tension_ground_N, state.speed_mps


def test_a_set_point_above_trim_hauls_in_to_the_length_whose_rest_tension_it_is() -> None:
    """Quick start (c)'s claim, checked against the statics: after 20 minutes of the PI loop with its set point
    800 N above trim, the trim (no dynamics, no controller) at the length the loop reached has the set point's
    drum tension, but for what the loop's last, slow haul-in adds (about 970 N per m/s of it, the README's other
    figure; 1000 N per m/s and 2 N allowed); a set point above the trim tension at 300 m ends at the 300 m
    limit, at rest, below its set point."""
    from tether_sim.params import with_overrides
    from tether_sim.system import solve_trim

    params = load_params()
    setpoint = solve_trim(params).tension_ground + 800.0
    length, _, speed = _closed_loop(setpoint, 1200.0)
    trim = solve_trim(with_overrides(params, {"tether.length": length}))
    assert speed <= 0.0 and abs(trim.tension_ground - setpoint) <= 1000.0 * abs(speed) + 2.0, (
        length, speed, trim.tension_ground, setpoint)
    readme = (ROOT / "README.md").read_text()
    reached, towards = (float(v) for v in re.search(r"hauls in to ([\d.]+) m in 20 minutes.*?towards about "
                                                     r"([\d.]+) m", readme, re.S).groups())
    assert abs(length - reached) <= 0.05 and towards < length, length
    at_minimum = solve_trim(with_overrides(params, {"tether.length": params.winch.min_length})).tension_ground
    setpoint = at_minimum + 300.0
    length, tension, speed = _closed_loop(setpoint, 900.0)
    assert length == pytest.approx(params.winch.min_length, abs=1e-3) and speed == 0.0 and tension < setpoint
