"""tether_sim.roots.brentq against scipy.optimize.brentq, of which it is a transcription.

The oracle is scipy itself: the same root to the last bit after the same evaluations (the same
sequence of x), on smooth, flat, steep and discontinuous functions, with the trim's tolerances and
scipy's defaults, and on the hull's own trim equation. Errors as scipy raises them.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from scipy import optimize

from tether_sim import hull as hm
from tether_sim.params import load_params
from tether_sim.roots import RTOL_MIN, brentq

FUNCTIONS: dict[str, tuple[Callable[[float], float], float, float]] = {
    "cubic": (lambda x: x**3 - 2.0 * x - 5.0, 2.0, 3.0),
    "cos": (lambda x: math.cos(x) - x, 0.0, 1.0),
    "flat near the root": (lambda x: (x - 0.3) ** 5, -1.0, 2.0),
    "steep": (lambda x: math.expm1(40.0 * (x - 0.7)), 0.0, 1.0),
    "step": (lambda x: -1.0 if x < 1.0 / 3.0 else 2.0, 0.0, 1.0),
    "root at an end": (lambda x: x - 1.5, 1.5, 3.0),
    "reversed bracket": (lambda x: math.tan(x) - 1.0, 1.2, 0.1),
    "large scale": (lambda x: 1.0e6 * math.sin(x * 1e-3), 2000.0, 4000.0),
}


def _traced(f: Callable[[float], float]) -> tuple[Callable[[float], float], list[float]]:
    calls: list[float] = []

    def traced(x: float) -> float:
        calls.append(x)
        return f(x)

    return traced, calls


@pytest.mark.parametrize("name", FUNCTIONS)
@pytest.mark.parametrize("tolerances", [{"xtol": 1e-14, "rtol": 1e-13, "maxiter": 200}, {}])
def test_same_root_and_evaluations_as_scipy(name: str, tolerances: dict[str, float]) -> None:
    f, a, b = FUNCTIONS[name]
    ours, our_calls = _traced(f)
    theirs, their_calls = _traced(f)
    root = brentq(ours, a, b, **tolerances)
    assert root == optimize.brentq(theirs, a, b, **tolerances)  # bit for bit
    assert our_calls == their_calls


def test_random_cubics_bit_for_bit() -> None:
    rng = np.random.default_rng(11)
    for _ in range(300):
        r, s, t = rng.normal(size=3)
        scale = 10.0 ** rng.uniform(-3, 6)

        def f(x: float, r: float = r, s: float = s, t: float = t, scale: float = scale) -> float:
            return scale * (x - r) * ((x - s) ** 2 + t * t + 0.1)

        a, b = r - rng.uniform(0.01, 3.0), r + rng.uniform(0.01, 3.0)
        assert brentq(f, a, b, xtol=1e-14, rtol=1e-13, maxiter=200) == optimize.brentq(
            f, a, b, xtol=1e-14, rtol=1e-13, maxiter=200)


def test_the_hull_trim_equation_bit_for_bit() -> None:
    """The moment about the confluence point as hull.trim solves it, over the wind range."""
    model = hm.HullModel.from_params(load_params())
    for wind in (0.5, 5.0, 12.5, 17.5, 25.0, 35.0):
        def moment(theta: float, wind: float = wind) -> float:
            return hm._moment_about_ct(model, theta, wind, 1.1, 0.0)

        trim = hm.trim(model, wind, 1.1)
        lo, hi = sorted((trim.theta - 0.01, trim.theta + 0.0137))
        assert brentq(moment, lo, hi, xtol=1e-14, rtol=1e-13, maxiter=200) == optimize.brentq(
            moment, lo, hi, xtol=1e-14, rtol=1e-13, maxiter=200)


def test_errors_as_scipy() -> None:
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="xtol too small"):
        brentq(math.sin, -1.0, 1.0, xtol=0.0)
    with pytest.raises(ValueError, match="rtol too small"):
        brentq(math.sin, -1.0, 1.0, rtol=RTOL_MIN / 2)
    with pytest.raises(ValueError, match="NaN"):
        brentq(lambda x: math.nan if x > 0.0 else -1.0, -1.0, 1.0)
    with pytest.raises(RuntimeError, match="converge"):
        brentq(lambda x: x**3 - 0.123, 0.0, 1.0, maxiter=3)
    with pytest.raises(RuntimeError, match="converge"):
        optimize.brentq(lambda x: x**3 - 0.123, 0.0, 1.0, maxiter=3)
