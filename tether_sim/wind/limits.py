"""What the wind models accept: the table's ranges for parameters, plausibility limits for the rest.

A value backed by a parameter of the table (``MeanWind(speed=...)`` is ``wind.speed``, a gust's
peak and length are ``gust.speed`` and ``gust.length``, the spectra's intensity and scale and the
synthesis band are ``turbulence.*``) is checked by that parameter's spec,
:meth:`tether_sim.params.ParameterSpec.check` (:func:`parameter`): the same range as the parameter
file, the command line and the ROS nodes, and a :class:`~tether_sim.params.ParameterError`.

Values that are not parameters -- positions, times, wind velocities of a record or of a steady
wind, convection speeds, frequencies -- have the physical plausibility limits below, checked by the
same function (:func:`tether_sim.params.check_value`), raising a plain :class:`ValueError` (a run
that cannot be done, exit status 1 on the command line, rather than a bad parameter). Every message
is one line naming the value and the allowed range. Only the public constructors and methods check;
what they pass on is trusted.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..params import check_value, check_values, parameter_spec

__all__ = [
    "MAX_ABS_PENETRATION_M",
    "MAX_ABS_POSITION_M",
    "MAX_ABS_RETARDED_TIME_S",
    "MAX_ABS_TIME_S",
    "MAX_ANGULAR_FREQUENCY",
    "MAX_FREQUENCY_HZ",
    "MAX_SPATIAL_FREQUENCY",
    "MAX_WIND_SPEED",
    "MIN_CONVECTION_SPEED",
    "array",
    "choice",
    "convection_speed",
    "number",
    "parameter",
    "points",
    "position",
    "time",
]

FloatArray = NDArray[np.float64]

MAX_ABS_POSITION_M = 1.0e7
"""Largest accepted |x|, |z| (m): far beyond any tether, small enough that nothing overflows."""

MAX_ABS_TIME_S = 1.0e9
"""Largest accepted |t| (s), about 30 years: simulation times, record times, a gust's onset."""

MAX_ABS_RETARDED_TIME_S = 2.0 * MAX_ABS_TIME_S
"""Largest accepted |t - (x - x0)/U| (s) at which a turbulence series is evaluated."""

MIN_CONVECTION_SPEED = 1.0e-3
"""Slowest mean wind (m/s) that may carry a gust or turbulence: U > 0, with a floor so Omega = omega/U stays finite."""

MAX_WIND_SPEED = 200.0
"""Largest |W_x|, |W_z| (m/s) of a measured record sample or a steady wind, and the fastest convection
speed: above any wind a tethered aerostat meets (the table's ``wind.speed`` stops at 80 m/s; with a
height profile the mean wind at the hull, which carries the gusts, may be faster than ``wind.speed``)."""

MAX_ABS_PENETRATION_M = 1.0e12
"""Largest |s| (m) at which the one-cosine profile is evaluated."""

MAX_SPATIAL_FREQUENCY = 1.0e12
"""Largest spatial frequency Omega (rad/m) at which a spectrum is evaluated."""

MAX_ANGULAR_FREQUENCY = 1.0e12
"""Largest angular frequency omega (rad/s) at which a spectrum is evaluated."""

MAX_FREQUENCY_HZ = 1.0e11
"""Largest frequency f (Hz) at which a spectrum is evaluated per hertz."""


def parameter(key: str, value: Any) -> Any:
    """``value`` checked by the spec of table key ``key`` (e.g. ``'wind.speed'``), converted to its kind."""
    return parameter_spec(key).check(value)


def number(name: str, value: Any, lo: float | None, hi: float | None, unit: str = "", *, lo_open: bool = False,
           kind: type = float) -> Any:
    """A value that is not a parameter, checked against a plausibility range ``[lo, hi]`` (``unit`` in the message)."""
    return check_value(name, value, kind, lo, hi, lo_open, unit=unit, error=ValueError)


def choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    """A string that is not a parameter, one of ``choices``."""
    return check_value(name, value, str, choices=choices, error=ValueError)  # type: ignore[no-any-return]


def array(name: str, values: ArrayLike, limit: float, unit: str) -> FloatArray:
    """``values`` as a float array, each finite, ``|value| <= limit``; else a ValueError naming the first bad one."""
    return check_values(name, values, -limit, limit, unit=unit, error=ValueError)


def position(name: str, value: Any) -> float:
    """A coordinate (m, ground frame), ``|value| <= MAX_ABS_POSITION_M``."""
    return number(name, value, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M, "m")  # type: ignore[no-any-return]


def time(value: Any, name: str = "t") -> float:
    """A time (s), ``|value| <= MAX_ABS_TIME_S``."""
    return number(name, value, -MAX_ABS_TIME_S, MAX_ABS_TIME_S, "s")  # type: ignore[no-any-return]


def points(x: ArrayLike, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Checked x, z (m, ground frame), broadcast to one shape."""
    x_array = array("x", x, MAX_ABS_POSITION_M, "m")
    z_array = array("z", z, MAX_ABS_POSITION_M, "m")
    if x_array.shape == z_array.shape:  # the usual case (tether nodes); broadcasting costs microseconds
        return x_array, z_array
    try:
        return tuple(np.broadcast_arrays(x_array, z_array))  # type: ignore[return-value]
    except ValueError:
        raise ValueError(f"x and z have shapes {x_array.shape} and {z_array.shape}, which do not broadcast") from None


def convection_speed(value: Any, what: str) -> float:
    """The speed U (m/s) carrying a frozen pattern (``what``) downwind, in [MIN_CONVECTION_SPEED, MAX_WIND_SPEED]."""
    speed: float = number(f"{what}: convection speed U", value, MIN_CONVECTION_SPEED, MAX_WIND_SPEED, "m/s")
    return speed
