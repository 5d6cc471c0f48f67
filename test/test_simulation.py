"""The simulation loop every front end shares (tether_sim.simulation): ground policy, failures, streamed wind.

The node translates messages to these calls; what it must never do (publish NaN, step past a
failure, run below the anchor with ``sim.below_anchor: fail``) is decided here and tested here.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from tether_checks import LOW_FLYING_HULL

from tether_sim.params import load_params
from tether_sim.simulation import GroundClearanceError, Simulation, StreamedSimulation, anchor_wind, with_triggered_gust
from tether_sim.wind import MeanWind, one_cosine_profile

# A strong, long down-gust over a low-flying hull's tether: it reaches below the anchor about
# 21 s after the gust's onset at the hull (15 m below at the deepest; measured with 'warn').
DIP = {**LOW_FLYING_HULL, "gust.speed": -15.0, "gust.length": 400.0, "wind.speed": 12.5, "gust.start": 2.0}


def _dip(policy: str) -> Simulation:
    return Simulation(load_params(None, overrides={**DIP, "sim.below_anchor": policy}), kind="gust")


def test_below_anchor_fail_stops_every_front_end():
    # studies: a recorded run stops with the error
    with pytest.raises(GroundClearanceError, match="below the anchor"):
        _dip("fail").run(40.0)
    # step by step (the node's path): advance() holds the last state above ground and reports why
    simulation = _dip("fail")
    last = None
    while (telemetry := simulation.advance()) is not None:
        last = telemetry
        assert simulation.time < 40.0
    assert "below the anchor" in simulation.failure
    assert last is not None and float(np.min(last.node_positions_m[1:, 1])) >= 0.0
    held = simulation.time
    assert simulation.advance() is None and simulation.time == held  # held until reset
    simulation.reset()
    assert simulation.failure == "" and simulation.time == 0.0


def test_below_anchor_warn_counts_and_carries_on():
    simulation = _dip("warn")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        columns = simulation.run(40.0)
    report = simulation.ground.as_dict()
    assert len(caught) == 1 and "carrying on" in str(caught[0].message)
    assert report["below_anchor_steps"] > 0 and report["below_anchor_deepest_m"] > 1.0
    assert columns["t_s"][-1] == pytest.approx(40.0)  # ran to the end


def test_solver_failure_holds_the_last_good_state():
    # one Newton iteration and no subdivision: the first step away from equilibrium cannot converge
    params = load_params(overrides={"sim.newton_max_iterations": 1, "sim.max_subdivisions": 0, "gust.start": 0.0})
    simulation = Simulation(params, kind="gust")
    while True:
        state, time = simulation.system.state_vector, simulation.time  # the last good state
        if simulation.advance() is None:
            break
        assert simulation.time < 60.0
    assert "solver failure" in simulation.failure
    assert simulation.time == time and np.array_equal(simulation.system.state_vector, state)
    assert simulation.advance() is None and simulation.time == time


def test_a_non_finite_state_is_never_returned(monkeypatch):
    simulation = Simulation(load_params(), kind="gust")
    assert simulation.advance() is not None
    before = simulation.system.state_vector, simulation.time
    real = simulation.system.observe
    monkeypatch.setattr(simulation.system, "observe",
                        lambda: (dataclasses.replace(real()[0], pitch_rad=math.nan), False))
    assert simulation.advance() is None and "non-finite" in simulation.failure
    assert simulation.time == before[1] and np.array_equal(simulation.system.state_vector, before[0])


def test_the_compiled_telemetry_pass_flags_what_check_telemetry_refuses():
    """observe()'s finiteness flag (one compiled pass) agrees with check_telemetry, whose message names the value."""
    from tether_sim.cable import PHI
    from tether_sim.messages import NonFiniteError, check_telemetry

    system = Simulation(load_params(), kind="gust").system
    telemetry, finite = system.observe()
    assert finite
    check_telemetry(telemetry)
    good = system.state_vector
    for where, message in (("q", "telemetry: nan"), ("node", "tether node positions: nan")):
        system.state_vector = good
        if where == "q":
            system.X[5] = math.nan  # through the views: the state_vector setter refuses non-finite states
        else:
            system.Y[5, PHI] = math.nan  # a node's angle: the positions above it
        telemetry, finite = system.observe()
        assert not finite
        with pytest.raises(NonFiniteError, match=message):
            check_telemetry(telemetry)


def test_streamed_wind_refusals_and_the_fast_lockstep():
    core = StreamedSimulation(load_params())
    dt = core.simulation.dt
    published, announced = [], []

    def publish(telemetry, steps):
        published.append((steps, telemetry.time_s))
        return True

    core.pump(publish, announced.append, lambda: False)
    assert published == [] and announced == []  # no wind at t = 0 yet: nothing happens
    core.receive(0.0, 20.0, 0.0)
    core.pump(publish, announced.append, lambda: False)
    assert published == [(0, 0.0)] and announced == [pytest.approx(dt)]  # step 0, then the clock of step 1
    with pytest.raises(ValueError, match="not after the last sample"):
        core.receive(0.0, 20.0, 0.0)
    core.refuse(0.0, "stamp not after the last sample")
    for k in range(1, 4):
        core.receive(k * dt, 20.0, 0.5)
        core.pump(publish, announced.append, lambda: False)
    # exactly one step per sample, in order, each announced before it is taken
    assert [steps for steps, _ in published] == [0, 1, 2, 3]
    assert [t for _, t in published] == pytest.approx([0.0, dt, 2 * dt, 3 * dt])
    assert announced == pytest.approx([k * dt for k in range(1, 5)])
    statuses = {s.name.split(": ")[1]: s for s in core.statuses("aerostat_node", "fast", None, 0)}
    assert statuses["wind input"].values["refused"] == "1" and statuses["wind input"].values["received"] == "5"


def test_streamed_record_stays_bounded():
    core = StreamedSimulation(load_params())
    dt = core.simulation.dt
    for k in range(1200):  # 120 s of samples at the step rate
        core.receive(k * dt, 20.0, 0.0)
        assert core.advance() is not None
    # kept: what the tether can still need (the hull's delay, 1.5 times over, plus 10 s) and no more
    needed = 1.5 * core.x_hull / core.convection_speed + 10.0
    assert len(core.wind) * dt <= needed + 50 * dt + 2 * dt


def test_one_convection_speed_for_the_cli_the_simulator_and_the_gust_node():
    # with a height profile the frozen field is carried at the mean wind at the trimmed hull: the
    # command line's field (at the hull), the node's streamed record and gust_node's field (at the anchor)
    params = load_params(overrides={"wind.profile": "power_law"})
    simulation = Simulation(params, kind="gust")
    hull_z = float(simulation.trim.hull_state[1])
    expected = float(MeanWind.from_params(params.wind).speed_at(hull_z))
    assert expected != pytest.approx(params.wind.speed, rel=1e-3)  # the profile matters here
    assert simulation.wind.convection_speed == pytest.approx(expected, rel=1e-12)
    assert StreamedSimulation(params).convection_speed == pytest.approx(expected, rel=1e-12)
    assert anchor_wind(params, "gust").convection_speed == pytest.approx(expected, rel=1e-12)


def test_anchor_wind_models_and_a_triggered_gust(tmp_path):
    params = load_params()
    steady = anchor_wind(params, "steady")
    zero = np.zeros(1)
    assert steady.velocity(zero, zero, 12.0)[0][0] == pytest.approx(params.wind.speed)
    # a gust triggered at t0 adds the one-cosine profile at the anchor on top of the model, and only it
    gusty = with_triggered_gust(steady, params, 10.0)
    passage = params.gust.length / gusty.convection_speed
    for t in (9.0, 10.0 + passage / 2, 10.0 + passage / 4, 11.0 + passage):
        expected = float(one_cosine_profile(gusty.convection_speed * (t - 10.0), params.gust.speed, params.gust.length))
        assert gusty.velocity(zero, zero, t)[1][0] == pytest.approx(expected, abs=1e-12)
    assert steady.velocity(zero, zero, 10.0 + passage / 2)[1][0] == 0.0  # the model itself is unchanged
    # a recorded wind from a CSV file, replayed from its first sample
    csv = tmp_path / "wind.csv"
    csv.write_text("t_s,wind_x_mps,wind_z_mps\n100,20,0\n101,21,1\n102,22,0\n")
    recorded = anchor_wind(params, "file", str(csv))
    assert recorded.velocity(zero, zero, 0.5)[0][0] == pytest.approx(20.5)
    with pytest.raises(ValueError, match="no such file"):
        anchor_wind(params, "file", str(tmp_path / "missing.csv"))
    with pytest.raises(ValueError, match="model = 'hurricane'"):
        anchor_wind(params, "hurricane")


def test_winch_status_levels():
    """'<node>: winch' on /diagnostics: OK braked or reeling, WARN held at a length limit while commanded
    towards it, WARN after the command timeout (then braked)."""
    from tether_sim.messages import OK, WARN
    from tether_sim.simulation import winch_status

    params = load_params(overrides={"winch.max_length": 980.5})  # 0.5 m of drum left above tether.length 980
    simulation = Simulation(params)
    status = winch_status("aerostat_node", simulation)
    assert (status.level, status.name) == (OK, "aerostat_node: winch") and "brake engaged" in status.message
    assert status.values == simulation.winch_diagnostics()
    for _ in range(40):  # 4 s paying out at 1 m/s: the 0.5 m are used up, the winch stops at the limit
        simulation.command_winch(1.0)
        assert simulation.advance() is not None
    status = winch_status("aerostat_node", simulation)
    assert status.level == WARN and "held at the max length limit (980.5 m)" in status.message, status.message
    assert status.values["winch_limit"] == "max" and status.values["winch_brake"] == "engaged"
    simulation.command_winch(-0.5)  # away from the limit: released, reeling in
    for _ in range(5):
        assert simulation.advance() is not None
    status = winch_status("aerostat_node", simulation)
    assert status.level == OK and "reeling at -" in status.message, status.message
    for _ in range(40):  # no command for 4 s (> command_timeout 1 s): decelerate, brake
        assert simulation.advance() is not None
    status = winch_status("aerostat_node", simulation)
    assert status.level == WARN and "command timed out" in status.message and "brake engaged" in status.message
    assert status.values["winch_command_timeout"] == "timed out"
