"""Static tether shapes against the elastic catenary, and the force balance with wind."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tether_sim.cable import CableProperties, constitutive, uniform_wind
from tether_sim.params import load_params
from tether_sim.statics import StaticsError, elastic_catenary, static_between, static_from_top
from tether_sim.tether import Tether

CALM_NO_DRAG = {"tether.drag_normal": 0.0, "tether.drag_tangential": 0.0}


def _props(**overrides: object) -> CableProperties:
    return CableProperties.from_params(load_params(overrides=overrides))


@pytest.mark.parametrize("top", [(500.0, 835.0), (200.0, 960.0)])
def test_no_wind_matches_the_elastic_catenary(top: tuple[float, float]) -> None:
    """Irvine's elastic catenary: end tensions and angles within 0.1 % at the default 51 nodes.

    Two taut shapes of the kind the aerostat holds (top tension 4.8 and 5.9 kN). The box scheme
    is second order in ds; measured errors at 51 nodes are below 7e-4 (docs/verification.md), so 0.1 %
    is met with margin; the sagging shape of the next test needs more nodes.
    """
    props = _props(**CALM_NO_DRAG)
    shape = static_between(props, top)
    exact = elastic_catenary(props, *top)
    assert shape.tension_top == pytest.approx(exact.tension_top, rel=1e-3)
    assert shape.tension_ground == pytest.approx(float(exact.tension(0.0)), rel=1e-3)
    assert shape.angle_top == pytest.approx(exact.angle_top, rel=1e-3)
    assert shape.angle_ground == pytest.approx(float(exact.angle(0.0)), rel=1e-3)
    # the whole shape, node by node, within 0.1 % of the tether length
    x, z = exact.position(props.arc_length)
    assert np.max(np.hypot(shape.x - x, shape.z - z)) < 1e-3 * props.length


def test_catenary_error_falls_at_second_order() -> None:
    """A sagging shape (ground tension only 360 N): the error falls as ds^2 (ratio 4 per halving)."""
    errors = []
    for nodes in (26, 51, 101):
        props = _props(**CALM_NO_DRAG, **{"tether.nodes": nodes})
        shape = static_between(props, (300.0, 900.0))
        exact = elastic_catenary(props, 300.0, 900.0)
        errors.append(abs(shape.tension_ground / float(exact.tension(0.0)) - 1.0))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    # second order gives 4 (exactly 4 for an O(ds^2) leading term; higher terms shift it a little)
    assert np.all((ratios > 3.6) & (ratios < 4.4)), ratios
    assert errors[-1] < 1e-3  # 0.1 % reached at 101 nodes for this sag


def _force_imbalance(nodes: int, wind_speed: float) -> float:
    """|end forces + weight + drag| on the whole static cable, relative to the top tension."""
    props = _props(**{"tether.nodes": nodes})
    wind = uniform_wind(wind_speed)
    shape = static_between(props, (450.0, 820.0), wind)
    phi, eps = shape.Y[:, 2], shape.Y[:, 3]
    tangent = np.stack((np.cos(phi), np.sin(phi)), axis=1)
    normal = np.stack((-np.sin(phi), np.cos(phi)), axis=1)
    T = shape.tension
    ends = T[-1] * tangent[-1] - T[0] * tangent[0]  # pulls of the hull and the anchor on the cable
    weight = np.array([0.0, -props.weight_per_length * props.length])
    # drag per unstretched length on a cable at rest: the air moves at W relative to it
    from tether_sim.atmosphere import air_density

    rho = air_density(props.atmosphere, shape.z)
    w_t = wind_speed * np.cos(phi)
    w_n = -wind_speed * np.sin(phi)
    drag_t = props.drag_coefficient_tangential * rho * w_t * np.abs(w_t) * (1 + eps)
    drag_n = props.drag_coefficient_normal * rho * w_n * np.abs(w_n) * (1 + eps)
    drag_density = drag_t[:, None] * tangent + drag_n[:, None] * normal
    drag = np.trapezoid(drag_density, dx=props.ds, axis=0)
    return float(np.linalg.norm(ends + weight + drag) / T[-1])


def test_force_balance_with_wind_closes_at_second_order() -> None:
    """End forces, weight and drag (trapezoidal rule) balance; the imbalance falls as ds^2."""
    imbalances = [_force_imbalance(n, 20.0) for n in (26, 51, 101)]
    ratios = np.array(imbalances[:-1]) / np.array(imbalances[1:])
    assert imbalances[1] < 1e-3
    assert np.all((ratios > 3.5) & (ratios < 4.5)), (imbalances, ratios)


def test_static_state_is_the_discrete_equilibrium() -> None:
    """A dynamic run from the static shape in the same wind stays put: top tension drift < 0.1 % in 100 s.

    The static march solves the box equations themselves, so the residual at t = 0 is round-off;
    the measured drift is ~1e-13 relative, far inside the 1e-3 bound.
    """
    params = load_params()
    props = CableProperties.from_params(params)
    wind = uniform_wind(20.0)
    shape = static_between(props, (450.0, 820.0), wind)
    tether = Tether(shape.Y, params, wind=wind, props=props)
    top = np.array([shape.x[-1], shape.z[-1]])
    drift = 0.0
    while tether.time < 100.0 - 1e-9:
        tether.step(params.sim.dt, lambda t: np.zeros(2), lambda t: top)
        drift = max(drift, abs(tether.tensions()[-1] / shape.tension_top - 1.0))
    assert drift < 1e-3
    assert tether.stats.subdivisions == 0


def test_from_top_and_between_agree() -> None:
    """Shooting (both ends given) and marching (top force given) are the same discrete problem."""
    props = _props()
    wind = uniform_wind(12.0)
    between = static_between(props, (350.0, 880.0), wind)
    from_top = static_from_top(props, between.tension_top, between.angle_top, wind, top_height_guess=880.0)
    assert from_top.x[-1] == pytest.approx(350.0, abs=1e-6)
    assert from_top.z[-1] == pytest.approx(880.0, abs=1e-6)


def test_isa_density_changes_the_drag() -> None:
    """With the ISA the air is thinner aloft than the fixed sea-level value: less drag, less tension."""
    isa = static_between(_props(), (450.0, 820.0), uniform_wind(20.0))
    fixed = static_between(_props(**{"atmosphere.model": "fixed", "atmosphere.density": 1.225}), (450.0, 820.0),
                           uniform_wind(20.0))
    assert isa.tension_top < fixed.tension_top


def test_unreachable_top_is_refused() -> None:
    with pytest.raises(StaticsError, match="out of reach"):
        static_between(_props(), (300.0, 1900.0))
    with pytest.raises(StaticsError, match="below the anchor"):
        static_between(_props(), (300.0, -10.0))


def test_tension_floor_and_exact_elasticity() -> None:
    """The regularised law: T = EA eps where taut, T >= floor always, no push."""
    props = _props()
    eps = np.array([-0.05, -1e-3, 0.0, 1e-4, 4.5e-4, 2e-3, 5e-3])
    law = constitutive(eps, props)
    assert np.all(law.T >= props.tension_floor)
    ea, floor = props.axial_stiffness, props.tension_floor
    # taut: exact to round-off once EA eps is some 40 floors or more (the floor's tail T_f exp(-(EA eps - T_f)/T_f)
    # is then below 1e-17 of the tension)
    assert law.T[-2:] == pytest.approx(ea * eps[-2:], rel=1e-12)
    assert math.isclose(law.dN[-1], ea, rel_tol=1e-12)
    # a few floors up, the tail itself: T = T_f + T_f ln(1 + e^x), x = (EA eps - T_f)/T_f, is EA eps + T_f ln(1 + e^-x)
    x = (ea * eps[4] - floor) / floor
    assert law.T[4] - ea * eps[4] == pytest.approx(floor * math.log1p(math.exp(-x)), rel=1e-6, abs=1e-9)
    # slack: the axial equation resists shortening with k_c, the tension stays at the floor
    assert law.T[0] == pytest.approx(props.tension_floor, rel=1e-9)
    assert law.dN[0] == pytest.approx(props.slack_axial_stiffness, rel=1e-9)
