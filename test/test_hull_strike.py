"""A hull that reaches the ground: a named end of the run, never a solver failure and never silence.

The model has no hull-ground contact, so a hull at the ground ends the run: the studies keep what was
computed up to then as a failed result (``event: ground_strike``) with the command that reproduces it,
the command line writes those outputs and exits 1 with one line, and the node's path
(:meth:`Simulation.advance`) holds the last state above ground with the reason.
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from tether_checks import LOW_FLYING_HULL

from tether_sim import cli
from tether_sim.hull import HullModel, hull_lowest_point_at
from tether_sim.messages import OK, WARN
from tether_sim.params import load_params, parse_override, with_overrides
from tether_sim.simulation import HullNearGroundWarning, Simulation, StreamedSimulation
from tether_sim.studies import RunFailedError, run_discrete
from tether_sim.sweep import load_spec, run_sweep

PRESET = "config/kari_32m_note_trim.yaml"
# The note-trim preset flies at 312 m at 32.5 m/s; a 25 m/s down-gust 1000 m long (six times the reference
# gust's speed) drives it into the ground about 25 s into the run (measured).
STRIKE = {"wind.speed": 32.5, "gust.speed": -25.0, "gust.length": 1000.0}


def _strike_params():
    return with_overrides(load_params(PRESET), STRIKE)


def _spheroid_lowest_by_sampling(model: HullModel, state: np.ndarray, samples: int = 721) -> float:
    """The envelope's lowest point by brute force: points of the spheroid's surface, rotated to the ground."""
    a, b = model.semi_length, model.radius
    centre_body = np.array(model.r_envelope)
    theta = state[2]
    lowest = math.inf
    for polar in np.linspace(0.0, math.pi, samples):
        for azimuth in (0.0, math.pi):  # the plane of the pitch holds the lowest point (z_b in it)
            along, across = a * math.cos(polar), b * math.sin(polar) * math.cos(azimuth)
            bx, bz = centre_body[0] + along, centre_body[1] + across
            # body x forward, z down -> ground (X downwind, Z up): x_b = (-cos, sin), z_b = (-sin, -cos)
            lowest = min(lowest, state[1] + bx * math.sin(theta) - bz * math.cos(theta))
    return lowest


def test_the_hull_lowest_point_is_the_spheroid_s_or_the_confluence_point_s():
    model = HullModel.from_params(load_params())
    h = model.constants()
    hull = load_params().hull
    level = np.array([0.0, 100.0, 0.0, 0.0, 0.0, 0.0])
    # level hull: the envelope's bottom is the radius below the axis, the axis cm_below above the mass centre;
    # the default confluence point hangs 6.0 m below the axis, 0.55 m under the envelope: it is the lowest
    envelope = 100.0 + hull.cm_below - 0.5 * hull.diameter
    confluence = 100.0 + hull.cm_below - hull.ct_below
    assert hull_lowest_point_at(h, level) == pytest.approx(min(envelope, confluence), abs=1e-12)
    assert confluence < envelope
    # nose straight up: the tail end of the envelope is lowest, half a length below its centre
    upright = np.array([0.0, 100.0, math.pi / 2, 0.0, 0.0, 0.0])
    centre_z = 100.0 - (0.5 * hull.length - hull.cm_aft)  # the centre is (L/2 - cm_aft) aft of the CM: below it
    assert hull_lowest_point_at(h, upright) == pytest.approx(centre_z - 0.5 * hull.length, abs=1e-9)
    # any pitch: the closed form against the sampled surface (sampling error below a (1 - cos(pi/720)) ~ 1e-4 m)
    for pitch_deg in (-40.0, -7.0, 3.0, 15.0, 60.0):
        state = np.array([0.0, 100.0, math.radians(pitch_deg), 0.0, 0.0, 0.0])
        sampled = _spheroid_lowest_by_sampling(model, state)
        exact = hull_lowest_point_at(h, state)
        c, s = math.cos(state[2]), math.sin(state[2])
        rx, rz = model.r_ct
        confluence_z = 100.0 + rx * s - rz * c
        assert exact == pytest.approx(min(sampled, confluence_z), abs=2e-3)


def test_a_downdraft_into_the_ground_ends_the_run_as_a_ground_strike():
    params = _strike_params()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(RunFailedError, match=r"the aerostat struck the ground at t = ") as failed:
            run_discrete(params, 80.0)
    result = failed.value.result
    assert not result.success and result.event == "ground_strike"
    assert result.summary["success"] is False and result.summary["event"] == "ground_strike"
    clearance, t, z = (result.columns[k] for k in ("hull_clearance_m", "t_s", "z_m"))
    # the record stops at the first level at or below the ground, and holds every level before it
    assert clearance[-1] <= 0.0 and np.all(clearance[:-1] > 0.0)
    dt = params.sim.dt
    assert np.allclose(np.diff(t), dt, rtol=0, atol=1e-9)
    assert result.summary["ended_at_s"] == pytest.approx(t[-1], abs=1e-9) and t[-1] < 80.0
    # the reported vertical speed is the mass centre's: the last step's mean dz/dt differs from the end value by
    # at most half the step times the change of vz over the step (a smooth descent: trapezoidal bound)
    vz = result.columns["vz_mps"]
    reported = float(failed.value.__cause__.vertical_speed_mps)
    assert reported == pytest.approx(vz[-1], abs=1e-9) and reported < -5.0
    assert (z[-1] - z[-2]) / dt == pytest.approx(0.5 * (vz[-1] + vz[-2]), abs=abs(vz[-1] - vz[-2]) + 1e-3)
    # it warned first, once, when the hull came within its radius of the ground
    near = [w for w in caught if issubclass(w.category, HullNearGroundWarning)]
    assert len(near) == 1 and result.summary["hull_near_ground_first_s"] < t[-1]
    assert 0.0 < clearance[np.searchsorted(t, result.summary["hull_near_ground_first_s"])] < 5.45


def test_the_node_path_holds_the_last_level_above_the_ground():
    params = _strike_params()
    simulation = Simulation(params, kind="gust")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HullNearGroundWarning)
        while simulation.advance() is not None:
            assert simulation.time < 80.0
    assert simulation.failure.startswith("ground strike, holding the last good state")
    assert "the aerostat struck the ground" in simulation.failure
    held = simulation.time
    assert hull_lowest_point_at(simulation.system.model.constants(), simulation.system.X) > 0.0
    assert simulation.advance() is None and simulation.time == held
    simulation.reset()
    assert simulation.failure == "" and simulation.advance() is not None


def test_the_command_line_writes_what_it_computed_and_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    out = tmp_path / "gust"
    sets = [arg for key, value in STRIKE.items() for arg in ("--set", f"{key}={value}")]
    status = cli.main(["discrete", "--config", PRESET, *sets, "--duration", "80", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 1
    errors = [line for line in err if ": error:" in line]
    assert len(errors) == 1 and "struck the ground" in errors[0] and str(out) in errors[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is False and summary["event"] == "ground_strike"
    with open(out / "timeseries.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert float(rows[-1]["t_s"]) == pytest.approx(summary["ended_at_s"])
    assert float(rows[-1]["hull_clearance_m"]) <= 0.0 < float(rows[-2]["hull_clearance_m"])
    assert (out / "fig2.png").stat().st_size > 0


def test_a_sweep_keeps_a_struck_run_as_a_row_that_says_how_to_reproduce_it(tmp_path: Path):
    # sigma 6 m/s at 32.5 m/s on a low-flying hull, 120 s runs: seed 2 strikes 41 s in (measured), seed 1 not
    spec = tmp_path / "spec.yaml"
    spec.write_text("defaults: {duration: 120, seed_base: 1, seeds: 2}\n"
                    "conditions:\n  - {name: violent, wind: 32.5, sigma: 6.0}\n")
    base = load_params(None, LOW_FLYING_HULL)
    conditions = load_spec(spec, base)
    rows = run_sweep(conditions, jobs=1, progress=False)
    ok, struck = rows
    assert ok["error"] == "" and ok["event"] == "" and ok["reproduce"] == ""
    assert struck["event"] == "ground_strike" and "struck the ground" in struck["error"]
    assert struck["hull_clearance_min_m"] <= 0.0 and 0.0 < struck["ended_at_s"] < 120.0
    # the command names every parameter that differs from the defaults: read back, it is the run's own
    command = struck["reproduce"].split()
    assert command[:4] == ["tether-sim", "turbulence", "--out", "OUT"]
    overrides = dict(parse_override(arg) for flag, arg in zip(command[4::2], command[5::2], strict=True)
                     if flag == "--set")
    run_params = with_overrides(conditions[0].params, {"turbulence.seed": 2})
    assert with_overrides(load_params(), overrides) == run_params


def test_the_node_s_diagnostics_warn_when_the_hull_is_within_its_radius_of_the_ground():
    streamed = StreamedSimulation(load_params())
    simulator = streamed.statuses("aerostat_node", "fast", None, 0)[0]
    assert simulator.level == OK and float(simulator.values["hull_clearance_m"]) > 700.0
    # level hull, its confluence point (6.0 m below the axis, the lowest point) put 3 m above the ground
    hull = load_params().hull
    X = streamed.simulation.system.X.copy()
    X[1], X[2] = 3.0 - hull.cm_below + hull.ct_below, 0.0
    streamed.simulation.system.X = X
    simulator = streamed.statuses("aerostat_node", "fast", None, 0)[0]
    assert simulator.level == WARN and "3.00 m above the ground, within its radius (5.45 m)" in simulator.message
    assert simulator.values["hull_clearance_m"] == "3.00"
