"""Wind: mean wind, the one-cosine discrete gust, von Karman turbulence and measured records, as frozen fields.

Ground frame of the whole simulator: ``x`` downwind (the mean wind blows along +x), ``z`` up, origin
at the tether anchor; SI units (m, s, m/s), angles in radians. A wind velocity is the pair
``(W_x, W_z)``; times are simulation times in seconds. Gust, turbulence and records are patterns
frozen in the air and carried downwind at one convection speed ``U`` (Taylor's hypothesis): what a
point ``dx`` further downwind sees, it sees ``dx / U`` later. The model, its normalisations, the
synthesis grid and its error bounds are written out in docs/model.md §3.

One subject per module; every public name is importable from here (``from tether_sim.wind import ...``):

==================================  ===========================================================================
:mod:`tether_sim.wind.gusts`        :class:`MeanWind` (uniform or power law, §3.1), :class:`OneCosineGust` and
                                    :func:`one_cosine_profile` (Eq. 24, §3.2)
:mod:`tether_sim.wind.spectra`      von Karman spectra (§3.3), :func:`harmonic_band`, :func:`synthesize_veers`,
                                    :class:`TurbulenceSeries` (Veers' synthesis, §3.4)
:mod:`tether_sim.wind.field`        :class:`WindModel` (the protocol the simulator uses), :class:`WindField`,
                                    :class:`FrozenTurbulence` (§3.5), :class:`SteadyWind`
:mod:`tether_sim.wind.records`      :class:`RecordedWind`, :class:`StreamingWind` and their :class:`WindRecord`
:mod:`tether_sim.wind.kernel`       :class:`WindKernel`, :func:`kernel_of` and the compiled point evaluations
                                    (:func:`winds_into`, :func:`sample_wind`, :func:`wind_at_times`, ...)
:mod:`tether_sim.wind.limits`       what is accepted: the table's ranges for parameter-backed values, named
                                    plausibility limits for positions, times, velocities, frequencies
==================================  ===========================================================================

Every public constructor and method checks its inputs (finite, in range) and raises a ValueError
naming the bad value and the allowed range, so no NaN leaves this package; a parameter-backed value
(``wind.speed``, ``gust.speed``, ``turbulence.sigma``, ...) is checked by the parameter table's own
spec (:meth:`tether_sim.params.ParameterSpec.check`), so its range is the table's.
"""

from __future__ import annotations

from .field import (
    LONGITUDINAL_PHASE_STREAM,
    WIND_MODELS,
    FrozenTurbulence,
    SteadyWind,
    WindField,
    WindKind,
    WindModel,
    convection_speed,
)
from .gusts import MeanWind, OneCosineGust, one_cosine_profile
from .kernel import (
    WindKernel,
    kernel_of,
    mean_speed_at,
    one_cosine_at,
    periodic_sample,
    record_sample,
    sample_wind,
    wind_at_times,
    winds_into,
)
from .limits import (
    MAX_ABS_PENETRATION_M,
    MAX_ABS_POSITION_M,
    MAX_ABS_RETARDED_TIME_S,
    MAX_ABS_TIME_S,
    MAX_ANGULAR_FREQUENCY,
    MAX_FREQUENCY_HZ,
    MAX_SPATIAL_FREQUENCY,
    MAX_WIND_SPEED,
    MIN_CONVECTION_SPEED,
)
from .records import RecordedWind, StreamingWind, WindRecord
from .spectra import (
    EXACT_VON_KARMAN_CONSTANT,
    MAX_SYNTHESIS_SAMPLES,
    SAMPLES_PER_PERIOD_AT_F_MAX,
    VON_KARMAN_CONSTANT,
    TurbulenceSeries,
    VonKarmanSpectrum,
    harmonic_band,
    synthesize_veers,
    von_karman_longitudinal_spectrum,
    von_karman_vertical_spectrum,
)

__all__ = [
    "EXACT_VON_KARMAN_CONSTANT",
    "LONGITUDINAL_PHASE_STREAM",
    "MAX_ABS_PENETRATION_M",
    "MAX_ABS_POSITION_M",
    "MAX_ABS_RETARDED_TIME_S",
    "MAX_ABS_TIME_S",
    "MAX_ANGULAR_FREQUENCY",
    "MAX_FREQUENCY_HZ",
    "MAX_SPATIAL_FREQUENCY",
    "MAX_SYNTHESIS_SAMPLES",
    "MAX_WIND_SPEED",
    "MIN_CONVECTION_SPEED",
    "SAMPLES_PER_PERIOD_AT_F_MAX",
    "VON_KARMAN_CONSTANT",
    "WIND_MODELS",
    "FrozenTurbulence",
    "MeanWind",
    "OneCosineGust",
    "RecordedWind",
    "SteadyWind",
    "StreamingWind",
    "TurbulenceSeries",
    "VonKarmanSpectrum",
    "WindField",
    "WindKernel",
    "WindKind",
    "WindModel",
    "WindRecord",
    "convection_speed",
    "harmonic_band",
    "kernel_of",
    "mean_speed_at",
    "one_cosine_at",
    "one_cosine_profile",
    "periodic_sample",
    "record_sample",
    "sample_wind",
    "synthesize_veers",
    "von_karman_longitudinal_spectrum",
    "von_karman_vertical_spectrum",
    "wind_at_times",
    "winds_into",
]
