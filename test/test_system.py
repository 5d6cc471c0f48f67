"""The coupled aerostat and tether: trim, equilibrium, sign conventions end to end, coupling accuracy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tether_checks import LOW_FLYING_HULL, StepAssembly, central_difference_jacobian

from tether_sim.cable import CableProperties
from tether_sim.params import load_params, with_overrides
from tether_sim.studies import run_discrete, run_turbulence, turbulence_params
from tether_sim.system import RECORD_COLUMNS, CoupledSystem, TrimError, solve_trim


def test_zero_wind_trim_is_net_lift_on_a_vertical_tether() -> None:
    """No wind: the tether pulls with the hull's net lift (B - W) g, hanging straight down."""
    params = load_params(overrides={"wind.speed": 0.0})
    trim = solve_trim(params)
    net_lift = (params.hull.buoyancy - params.hull.weight) * params.environment.gravity
    assert trim.tension_top == pytest.approx(net_lift, rel=1e-12)
    # the anchor carries the net lift less the tether's weight
    weight = params.tether.mass_per_length * params.tether.length * params.environment.gravity
    assert trim.tension_ground == pytest.approx(net_lift - weight, rel=1e-9)
    assert trim.tether.angle_top == pytest.approx(math.pi / 2, abs=1e-12)
    assert np.max(np.abs(trim.tether.x)) < 1e-9


def test_trim_is_an_equilibrium_of_the_coupled_step() -> None:
    """A run with no gust stays at trim: top tension drift below 0.5 % over 200 s (measured ~1e-11)."""
    params = load_params()
    system = CoupledSystem.at_trim(params)
    drift = 0.0
    while system.time < 200.0 - 1e-9:
        system.step()
        drift = max(drift, abs(system.telemetry().tension_top_N / system.trim.tension_top - 1.0))
    assert drift < 5e-3
    assert drift < 1e-8  # the trim is the discrete equilibrium, not merely close to it
    assert system.stats.subdivisions == 0


def test_trim_tracks_the_wind() -> None:
    """Stronger wind: more drag, the hull is blown downwind and down, the tether pulls harder."""
    trims = [solve_trim(load_params(overrides={"wind.speed": u})) for u in (5.0, 12.5, 20.0)]
    tensions = [t.tension_top for t in trims]
    offsets = [t.hull_state[0] for t in trims]
    heights = [t.hull_state[1] for t in trims]
    assert tensions == sorted(tensions)
    assert offsets == sorted(offsets)
    assert heights == sorted(heights, reverse=True)


def test_blown_down_tether_is_refused_clearly_without_a_ground() -> None:
    """Without a ground (the note's model, ``sim.below_anchor: fail``) a hull that cannot hold its tether
    above the anchor is reported, not returned through the ground."""
    # a hull that flies low (a near-zero trim angle makes little lift): at 40 m/s its tether would leave
    # the anchor downwards
    with pytest.raises(TrimError, match=r"blown down: at wind 40 m/s .* below it"):
        solve_trim(load_params(None, {**LOW_FLYING_HULL, "wind.speed": 40.0, "sim.below_anchor": "fail"}))


def test_blown_down_tether_lies_on_the_ground_and_starts_at_rest() -> None:
    """With the ground (``contact``, the default) the same trim has its lower tether lying on the ground:
    no node sinks below the resting level by more than the contact's static deflection, the anchor angle is
    zero (the grounded stretch is horizontal), and a coupled run from it stays put (the trim is the
    discrete equilibrium of the contact model too: drift at round-off, < 1e-9 m/s and 1e-9 rad)."""
    params = load_params(None, {**LOW_FLYING_HULL, "wind.speed": 40.0})
    trim = solve_trim(params)
    props = CableProperties.from_params(params)
    assert props.ground is not None
    deflection = props.ground.static_deflection(props.weight_per_length)
    shape = trim.tether
    assert shape.grounded_length > 5 * props.ds  # blown down: several boxes on the ground
    assert float(np.min(shape.z)) > -deflection
    assert abs(shape.angle_ground) < 1e-6
    system = CoupledSystem.at_trim(params)
    Y0, X0 = system.Y.copy(), system.X.copy()
    for _ in range(20):
        system.step()
    assert np.max(np.abs(system.Y[:, :3] - Y0[:, :3])) < 1e-9
    assert np.max(np.abs(system.X - X0)) < 1e-9
    assert system.stats.subdivisions == 0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_an_up_gust_raises_the_angle_of_attack(sign: float) -> None:
    """Sign conventions end to end: an up-gust (positive gust.speed) raises alpha at the hull, a down-gust
    lowers it, first of all while the gust builds up over the hull."""
    params = load_params(overrides={"gust.speed": sign * 4.11, "gust.start": 2.0})
    result = run_discrete(params, duration=4.0)
    c = result.columns
    alpha_trim = result.summary["alpha_trim_deg"]
    rising = (c["t_s"] > 2.0) & (c["t_s"] <= 4.0)  # the first half of the 6.56 s passage
    assert np.all(sign * (c["alpha_deg"][rising] - alpha_trim) > 0.0)
    assert sign * (c["gust_w_mps"][rising][-1]) > 0.0


def _peak_and_series(dt: float, theta: float, nodes: int | None = None) -> tuple[float, np.ndarray]:
    overrides = {"sim.dt": dt, "sim.theta": theta, "sim.newton_tolerance": 1e-10}
    if nodes is not None:
        overrides["tether.nodes"] = nodes
    result = run_discrete(load_params(overrides=overrides), duration=30.0)
    c = result.columns
    seconds = np.arange(0.0, 30.0 + 1e-9, 1.0)
    return result.summary["tension_top_max_N"], np.interp(seconds, c["t_s"], c["tension_top_N"])


def test_coupling_is_second_order_at_theta_half() -> None:
    """Successive halvings of dt and ds on the reference gust (theta = 0.5): differences fall by 4.

    The monolithic step is the trapezoidal rule for hull and tether together, so the observed order
    must be 2. Space is refined with time, keeping the tether's Courant numbers fixed: refining dt
    alone leaves its unresolved axial modes outside the asymptotic range. Measured 2.20 (docs/verification.md,
    bench/convergence_coupled.py); the bound [1.7, 2.3] allows for the next term.
    """
    series = [_peak_and_series(dt, 0.5, nodes)[1] for dt, nodes in ((0.2, 51), (0.1, 101), (0.05, 201))]
    coarse = np.max(np.abs(series[0] - series[1]))
    fine = np.max(np.abs(series[1] - series[2]))
    order = math.log2(coarse / fine)
    assert 1.7 < order < 2.3, order


def test_halving_the_default_step_changes_the_gust_peak_by_less_than_one_percent() -> None:
    params = load_params()
    peak, _ = _peak_and_series(params.sim.dt, params.sim.theta)
    peak_half, _ = _peak_and_series(params.sim.dt / 2, params.sim.theta)
    assert abs(peak / peak_half - 1.0) < 0.01


def test_stable_at_the_default_step() -> None:
    """After the reference gust the free oscillation decays: no growth over 150 s at the default step."""
    result = run_discrete(load_params(), duration=150.0)
    c = result.columns
    t, tension = c["t_s"], c["tension_top_N"]
    trim = result.summary["tension_top_trim_N"]
    early = np.max(np.abs(tension[(t > 12.0) & (t < 30.0)] - trim))
    late = np.max(np.abs(tension[t > 130.0] - trim))
    assert late < early
    assert result.summary["step_subdivisions"] == 0


def test_turbulence_runs_are_reproducible_bit_for_bit() -> None:
    base = load_params()
    a = run_turbulence(turbulence_params(base, 17.5, 0.9, 30.0, 7))
    b = run_turbulence(turbulence_params(base, 17.5, 0.9, 30.0, 7))
    c = run_turbulence(turbulence_params(base, 17.5, 0.9, 30.0, 8))
    for key in ("tension_top_N", "z_m", "pitch_deg", "gust_w_mps"):
        assert np.array_equal(a.columns[key], b.columns[key])
    assert not np.array_equal(a.columns["tension_top_N"], c.columns["tension_top_N"])


def test_top_node_follows_the_confluence_point_for_an_hour() -> None:
    """A 3600 s turbulence run (sigma 0.9 m/s at 17.5 m/s, a Table 3 condition): the integrated top node
    stays within 0.1 m of the confluence point (measured 3 mm; docs/verification.md for stronger turbulence)."""
    params = turbulence_params(load_params(), 17.5, 0.9, 3600.0, 1)
    result = run_turbulence(params)
    assert result.summary["top_gap_max_m"] < 0.1
    assert result.summary["tension_top_std_N"] > 0.0


def test_gusts_on_the_hull_only_switch() -> None:
    """With wind.gusts_on_tether false the tether sees only the mean wind: a different response, while
    the hull's own gust is the same. With it true the run starts early enough for the gust to cross
    the anchor after the start (the frozen field reaches the anchor x_hull/U before the hull)."""
    on = run_discrete(load_params(), duration=12.0)
    off = run_discrete(with_overrides(load_params(), {"wind.gusts_on_tether": False}), duration=12.0)
    x_hull, speed = on.summary["downwind_offset_trim_m"], on.summary["wind_mps"]
    assert on.summary["lead_in_start_s"] <= on.summary["gust_start_s"] - x_hull / speed - 1.0 + 1e-9
    assert off.summary["lead_in_start_s"] == 0.0
    common = on.columns["t_s"] >= -1e-9
    assert np.allclose(on.columns["t_s"][common], off.columns["t_s"])
    # the same gust at the hull (the step times differ by round-off: -23.4 + k dt against k dt)
    assert np.allclose(on.columns["gust_w_mps"][common], off.columns["gust_w_mps"], rtol=0, atol=1e-9)
    assert not np.allclose(on.columns["tension_top_N"][common], off.columns["tension_top_N"])


def _envelope_rate_after_a_small_gust(params, early: tuple[float, float], late: tuple[float, float]) -> float:
    """Growth rate (1/s) of the top tension's departure from trim after a 0.2 m/s reference gust:
    the log ratio of its largest value in the ``late`` window (s) to that in the ``early`` one, over
    the time between the windows' starts."""
    result = run_discrete(with_overrides(params, {"gust.speed": 0.2}), duration=late[1])
    c = result.columns
    deviation = np.abs(c["tension_top_N"] - result.summary["tension_top_trim_N"])
    t = c["t_s"]
    first = np.max(deviation[(t >= early[0]) & (t < early[1])])
    last = np.max(deviation[(t >= late[0]) & (t < late[1])])
    return math.log(last / first) / (late[0] - early[0])


def test_linear_stability_predicts_the_nonlinear_growth() -> None:
    """The trim's least-damped mode from the linearised step matches what a small gust excites.

    Default geometry at 22.5 m/s with the note's static aerodynamics alone (``aero.rate_terms: none``):
    the pitch-heave mode (0.16 Hz) grows (the note's coefficients have no pitch damping; docs/results.md). A
    0.2 m/s gust excites it; the envelope of the tension oscillation must grow at the linear rate:
    between windows 50 s apart, within 25 % of the rate (the envelope of a single mode is exact up to
    the other, decaying modes and the gust's own transient).
    """
    from tether_sim.linear import trim_modes

    params = load_params(overrides={"wind.speed": 22.5, "aero.rate_terms": "none"})
    mode = trim_modes(params)[0]
    assert mode.growth_rate_per_s > 0.0 and 0.1 < mode.frequency_hz < 0.25
    measured = _envelope_rate_after_a_small_gust(params, early=(40.0, 65.0), late=(90.0, 115.0))
    assert measured == pytest.approx(mode.growth_rate_per_s, rel=0.25)


def test_fins_rate_terms_damp_the_pitch_heave_mode_as_the_linear_step_predicts() -> None:
    """The stable counterpart: the same trim with the fins' pitch-rate terms (the default).

    Linearised, no mode grows, and the pitch-heave mode (0.1-0.25 Hz) that grew without the rate
    terms is damped by more than 0.1 1/s (bench/stability_trim.py: -0.25 1/s from 12.5 m/s up): the
    least-damped mode is then a slow, non-oscillatory one (-0.043 1/s). After the same 0.2 m/s gust the
    faster modes have died out by 50 s, so the envelope of the tension's departure from trim must decay
    at the least-damped rate: between windows 25 s apart (50-75 s and 75-100 s), within the same 25 %
    as above. Without the rate terms (the test above) it grows instead.
    """
    from tether_sim.linear import trim_modes

    params = load_params(overrides={"wind.speed": 22.5})
    assert params.aero.rate_terms == "fins"
    modes = trim_modes(params)
    assert modes[0].growth_rate_per_s < 0.0
    pitch_heave = [m for m in modes if 0.1 < m.frequency_hz < 0.25]
    assert pitch_heave and max(m.growth_rate_per_s for m in pitch_heave) < -0.1
    measured = _envelope_rate_after_a_small_gust(params, early=(50.0, 75.0), late=(75.0, 100.0))
    assert measured == pytest.approx(modes[0].growth_rate_per_s, rel=0.25)


def _telemetry_from_helpers(system: CoupledSystem) -> dict[str, object]:
    """What :meth:`CoupledSystem.telemetry` reports, from the public array helpers one by one (its
    definition, and how it was computed before one compiled pass did it)."""
    from tether_sim.cable import EPS, constitutive, end_forces, node_positions
    from tether_sim.hull import air_data, body_to_ground, confluence_point

    X, Y = system.X, system.Y
    cp, _ = confluence_point(X, system.model)
    x, z = node_positions(Y, system.props)
    tensions = constitutive(Y[:, EPS], system.props).T
    w_x, w_z = system.wind.velocity(np.array([X[0], 0.0]), np.array([X[1], 0.0]), system.time)
    vx, vz = body_to_ground(X[2], X[3], X[4])
    on_hull, on_anchor = end_forces(Y, system.props)
    return {
        "time_s": system.time, "hull_position_m": (X[0], X[1]), "pitch_rad": X[2], "hull_velocity_mps": (vx, vz),
        "pitch_rate_radps": X[5], "body_velocity_mps": (X[3], X[4]),
        "alpha_deg": math.degrees(float(air_data(X, np.array([w_x[0], w_z[0]]))[0])),
        "confluence_point_m": cp, "tether_force_on_hull_N": on_hull, "tether_force_on_anchor_N": on_anchor,
        "tension_top_N": tensions[-1], "tension_ground_N": tensions[0], "node_positions_m": np.column_stack((x, z)),
        "node_tensions_N": tensions, "wind_at_hull_mps": (w_x[0], w_z[0]), "wind_at_anchor_mps": (w_x[1], w_z[1]),
    }


def test_telemetry_is_the_helpers_numbers_to_round_off() -> None:
    """200 steps through a gust: every number of the compiled telemetry equals the helpers' to round-off.

    Not bit for bit: the compiled telemetry inlines the same helpers (confluence_point_at, ...), and under
    the fast-math contraction the compiled code may use (tether_sim.jit.FAST_MATH, 'contract') LLVM may fuse a
    multiply-add across the inlined boundary where the helper's own compiled wrapper does not, which moves
    the last bit or two; whether it does depends on what was compiled in the process and what came from the
    cache (a fresh clone's first run differed in the confluence point's last bit, a warm cache did not).
    8 ulps relative (1.8e-15), and 1e-12 absolute for numbers that are zero, bound that and nothing else: a
    wrong formula or a stale value is off by far more."""
    system = CoupledSystem.at_trim(load_params(None, {"sim.dt": 0.02}), kind="gust")
    earlier = system.telemetry()
    kept = {name: np.array(value, copy=True) for name, value in vars(earlier).items()}
    for _ in range(200):
        telemetry = system.telemetry()
        for name, expected in _telemetry_from_helpers(system).items():
            got = getattr(telemetry, name)
            np.testing.assert_allclose(np.asarray(got, dtype=float), np.asarray(expected, dtype=float),
                                       rtol=8 * np.finfo(float).eps, atol=1e-12, err_msg=name)
            if isinstance(got, tuple):
                assert all(type(v) is float for v in got), name
        system.step()
    for name, value in kept.items():  # a telemetry is never changed by later steps
        assert np.array_equal(np.asarray(getattr(earlier, name)), value), name


def _step_as_before(system: CoupledSystem, dt: float) -> None:
    """A step as CoupledSystem.step took it through the Python layers (wrappers, closure, subdivision)."""
    from tether_sim.cable import drift_correction_into, node_positions
    from tether_sim.hull import confluence_point
    from tether_sim.step import advance_subdivided

    cp, _ = confluence_point(system.X, system.model)
    x, z = node_positions(system.Y, system.props)
    gap, correction = np.array([0.0, 0.0, system.top_gap_max]), np.zeros(2)
    drift_correction_into(float(cp[0]), float(cp[1]), float(x[-1]), float(z[-1]),
                          system.sim.position_correction_time, gap, correction)
    system.top_gap, system.top_gap_max = gap[:2], float(gap[2])
    kernel = system.wind.kernel()

    def leaf(t_old: float, t_new: float) -> None:
        system.solver.advance(system._state, t_old, t_new, correction, kernel)
        system.time = t_new

    advance_subdivided(leaf, system.time, system.time + dt, system.sim.max_subdivisions, system.stats)
    system.stats.steps += 1


def test_the_direct_step_is_the_layered_step_bit_for_bit() -> None:
    """CoupledSystem.step (advance_level called directly) takes the very steps the Python layers took."""
    params = load_params(None, {"sim.dt": 0.02})
    fast = CoupledSystem.at_trim(params, kind="gust")
    slow = CoupledSystem(params, fast.trim, fast.wind)
    row, expected = np.zeros(len(RECORD_COLUMNS)), np.zeros(len(RECORD_COLUMNS))
    for _ in range(200):
        fast.step(row=row)
        _step_as_before(slow, params.sim.dt)
        assert fast.time == slow.time
        assert np.array_equal(fast.state_vector, slow.state_vector)
        assert np.array_equal(fast.top_gap, slow.top_gap) and fast.top_gap_max == slow.top_gap_max
        slow.record(expected)
        assert np.array_equal(row, expected)
    assert fast.stats.newton_iterations == slow.stats.newton_iterations and fast.stats.steps == slow.stats.steps


def test_a_subdivided_step_is_the_layered_step_bit_for_bit() -> None:
    """Steps that fail whole and are halved (two Newton iterations allowed) end where the layered path ended."""
    params = load_params(None, {"sim.dt": 0.5, "sim.newton_max_iterations": 2, "sim.max_subdivisions": 6,
                                "gust.start": 0.0})
    fast = CoupledSystem.at_trim(params, kind="gust")
    slow = CoupledSystem(params, fast.trim, fast.wind)
    for _ in range(40):
        fast.step()
        _step_as_before(slow, params.sim.dt)
        assert fast.time == slow.time and np.array_equal(fast.state_vector, slow.state_vector)
    assert fast.stats.subdivisions == slow.stats.subdivisions > 0
    assert fast.stats.newton_iterations == slow.stats.newton_iterations


def test_run_recorded_refuses_a_buffer_it_would_overrun() -> None:
    """The compiled loop writes a row of RECORD_COLUMNS per level unchecked: a narrower or shorter buffer
    must be refused before it runs (it once corrupted the heap of a benchmark that kept an old width)."""
    system = CoupledSystem.at_trim(load_params())
    ends = system.time + 0.1 * np.arange(1, 4)
    with pytest.raises(ValueError, match=r"rows of shape \(4, 15\)"):
        system.run_recorded(ends, np.empty((4, 15)))
    with pytest.raises(ValueError, match="expected at least"):
        system.run_recorded(ends, np.empty((3, len(RECORD_COLUMNS))))  # 3 steps record levels 1..3: rows 0..3
    time_before = system.time
    system.run_recorded(ends, np.empty((4, len(RECORD_COLUMNS))))
    assert system.time == pytest.approx(time_before + 0.3)


def test_the_coupled_steps_jacobian_matches_finite_differences() -> None:
    """The coupled step's own Jacobian (step._jacobian, what Newton factors: the tether's rows, the top rows
    through the confluence point's velocity, the hull's rows and the tether's force on the hull) equals central
    differences of the step's own residual (step._evaluate), at a level off the trim (the tether and the hull
    moving, pitched), in the steady uniform wind and a fixed density (the Jacobian leaves out how wind and
    density change with position: here they do not)."""
    params = load_params(overrides={"tether.nodes": 9, "atmosphere.model": "fixed", "wind.profile": "uniform"})
    system = CoupledSystem.at_trim(params)
    rng = np.random.default_rng(21)
    n_cable = 4 * system.props.nodes
    spread = np.concatenate((np.tile([0.3, 0.3, 0.02, 1e-5], system.props.nodes), [0.5, 0.5, 0.02, 0.3, 0.3, 0.02]))
    old = system.state_vector + rng.normal(scale=spread)
    new = old + 0.3 * rng.normal(scale=spread)
    assembly = StepAssembly(system.solver, old, 0.0, 0.05, np.array([0.01, -0.02]), system.wind)
    J = assembly.jacobian(new)
    J_fd = central_difference_jacobian(assembly, new, relative_step=1e-6)
    # the coupling's entries are there to be checked: top rows in the hull's columns, hull rows in phi_top, eps_top
    assert np.all(np.abs(J[n_cable - 2 : n_cable, n_cable + 2 :]).max(axis=1) > 0.1)
    assert np.all(np.abs(J[n_cable:, n_cable - 2 : n_cable]).max(axis=0) > 1.0)
    # central differences: O(h^2) truncation and O(eps_machine |R| / h) round-off, ~1e-6 of each column's scale
    assert np.max(np.abs(J - J_fd) / np.max(np.abs(J_fd), axis=0)) < 1e-5
