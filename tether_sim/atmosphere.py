"""Air density: the ICAO/ISA standard troposphere, or a fixed value.

Altitudes are geometric heights above mean sea level in metres; the model is valid in the
troposphere (below 11 km), which is all a tethered aerostat reaches.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .jit import compiled
from .params import AtmosphereParams

SEA_LEVEL_TEMPERATURE_K = 288.15
SEA_LEVEL_PRESSURE_PA = 101_325.0
LAPSE_RATE_K_PER_M = 0.0065
GAS_CONSTANT_AIR = 287.052_87  # J/(kg K)
ISA_GRAVITY = 9.806_65  # m/s^2, the standard's own constant (not the simulation's g)
TROPOPAUSE_M = 11_000.0

_EXPONENT = ISA_GRAVITY / (GAS_CONSTANT_AIR * LAPSE_RATE_K_PER_M)


@compiled
def isa_density_at(altitude_m: float) -> float:
    """ISA troposphere density (kg/m^3) at one altitude (m above mean sea level): the one definition.

    The altitude is clipped to [-1000 m, 11000 m], the troposphere's range (the simulator reports
    positions outside that range elsewhere; density never becomes NaN here).
    """
    h = min(max(altitude_m, -1000.0), TROPOPAUSE_M)
    temperature = SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_K_PER_M * h
    pressure = SEA_LEVEL_PRESSURE_PA * math.pow(temperature / SEA_LEVEL_TEMPERATURE_K, _EXPONENT)
    return pressure / (GAS_CONSTANT_AIR * temperature)


@compiled
def _isa_density_points(altitude_m: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    for j in range(altitude_m.size):
        out[j] = isa_density_at(altitude_m[j])


def isa_density(altitude_m: ArrayLike) -> NDArray[np.float64]:
    """ISA troposphere density (kg/m^3) at ``altitude_m`` above mean sea level (:func:`isa_density_at` at
    each point; arrays of any shape)."""
    altitude = np.asarray(altitude_m, dtype=float)
    out = np.empty(altitude.size)
    _isa_density_points(np.ascontiguousarray(altitude).ravel(), out)
    return out.reshape(altitude.shape)


def air_density(atmosphere: AtmosphereParams, height_above_anchor_m: ArrayLike) -> NDArray[np.float64]:
    """Air density (kg/m^3) at points ``height_above_anchor_m`` above the tether anchor."""
    heights = np.asarray(height_above_anchor_m, dtype=float)
    if atmosphere.model == "fixed":
        return np.full_like(heights, atmosphere.density)
    return isa_density(atmosphere.anchor_altitude + heights)


def atmosphere_constants(atmosphere: AtmosphereParams) -> NDArray[np.float64]:
    """The atmosphere as the compiled step sees it: ``[fixed (1.0) or ISA (0.0), density, anchor altitude]``."""
    return np.array([1.0 if atmosphere.model == "fixed" else 0.0, atmosphere.density, atmosphere.anchor_altitude])


@compiled
def density_at(constants: NDArray[np.float64], height_above_anchor_m: float) -> float:
    """Air density (kg/m^3) at one height (m above the anchor): :func:`air_density` for compiled code.

    ``constants`` from :func:`atmosphere_constants`.
    """
    if constants[0] != 0.0:
        return constants[1]
    return isa_density_at(constants[2] + height_above_anchor_m)
