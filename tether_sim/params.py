"""The parameter tree: one typed structure, loaded from a ``ros__parameters`` YAML file.

Every number the physics uses lives in ``config/*.yaml`` (the ROS 2 parameter-file format, so the
nodes read the very same file with ``--params-file``). This module only knows the *shape* of the
tree: each section is a frozen dataclass whose fields carry their unit, meaning and allowed range
in ``field(metadata=...)``. No field has a default value here: the values come from the YAML file,
so there is exactly one place where a default is written down.

Loading validates everything: an unknown key, a missing key, a wrong type or a value outside its
allowed range raises :class:`ParameterError` with a message that names the dotted key and the range.

The ranges of this table are the only ones: :func:`check_value` is the project's one range check,
used by the loader, by :meth:`ParameterSpec.check` (the wind models check a parameter-backed value
through ``parameter_spec(key).check(value)``) and by the ROS nodes' own parameters.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import os
import re
import sys
import typing
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

__all__ = [
    "ParameterError",
    "ParameterSpec",
    "Params",
    "check_value",
    "check_values",
    "default_config_path",
    "flatten",
    "load_params",
    "parameter_spec",
    "parameter_specs",
    "parse_override",
    "range_text",
    "with_overrides",
]


# libyaml's parser (C) where PyYAML has it, under the same (Python) resolver and safe constructor: the
# same documents, and the default file in a tenth of the pure-Python parser's 30 ms (every start of a node)
_SafeLoader: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Yaml12Loader(_SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats (``16.3e9``), as ROS 2's yaml-cpp reads them."""


_Yaml12Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def yaml_load(text: str) -> Any:
    """Parse YAML text the way ROS 2 parameter files are parsed (YAML 1.2 numbers)."""
    return yaml.load(text, Loader=_Yaml12Loader)


class ParameterError(ValueError):
    """A parameter file or override is invalid; the message names the key and the allowed range."""


def _spec(
    unit: str,
    doc: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: tuple[str, ...] | None = None,
    at_once: bool = False,
) -> Any:
    """A dataclass field with no default and its documentation and range in the metadata.

    ``at_once``: a running simulator (``aerostat_node``) applies a change of the key at once, because
    it reads the key afresh at every use; otherwise the change takes effect when the simulator is
    rebuilt from trim (its ``~/reset``), since the trim, the compiled step and the winch are built from it.
    """
    return field(
        metadata={
            "at_once": at_once,
            "unit": unit,
            "doc": doc,
            "lo": lo,
            "hi": hi,
            "lo_open": lo_open,
            "hi_open": hi_open,
            "choices": choices,
        }
    )


# --------------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TetherParams:
    """The tether (Table 1 of the note). Unstretched quantities throughout."""

    length: float = _spec("m", "unstretched deployed length L", lo=0.0, lo_open=True, hi=1.0e5)
    diameter: float = _spec("m", "cable diameter d", lo=0.0, lo_open=True, hi=1.0)
    mass_per_length: float = _spec(
        "kg/m", "mass per unit unstretched length m (no added mass of air)", lo=0.0, lo_open=True, hi=1.0e3
    )
    elastic_modulus: float = _spec(
        "Pa", "Young's modulus E_T; axial stiffness E_T*A_T with A_T = pi d^2/4", lo=0.0, lo_open=True, hi=1.0e13
    )
    drag_tangential: float = _spec("-", "tangential (skin-friction) drag coefficient C_Dt", lo=0.0, hi=10.0)
    drag_normal: float = _spec("-", "normal (cross-flow) drag coefficient C_Dn", lo=0.0, hi=10.0)
    drag_tangential_reference: str = _spec(
        "-",
        "reference length of the tangential drag: 'perimeter' (pi d, the wetted perimeter) or 'diameter'",
        choices=("perimeter", "diameter"),
    )
    drag_normal_reference: str = _spec(
        "-",
        "reference length of the normal drag: 'diameter' (projected width d) or 'perimeter' (the note as printed)",
        choices=("diameter", "perimeter"),
    )
    nodes: int = _spec("-", "number of nodes N of the box scheme (N-1 boxes)", lo=3, hi=100000)
    tension_floor: float = _spec(
        "N",
        "slack regularisation, part 1: the tension never falls below this floor T_f (a smooth floor, "
        "T = T_f + EA*d*ln(1+exp((eps - T_f/EA)/d)), d = T_f/EA; above a few T_f it is EA*eps exactly). "
        "It keeps the transverse wave speed at least sqrt(T_f/m)",
        lo=0.0,
        lo_open=True,
        hi=1.0e5,
    )
    slack_axial_stiffness_ratio: float = _spec(
        "-",
        "slack regularisation, part 2: in a slack stretch (eps < 0) the axial momentum equation resists "
        "further shortening with stiffness ratio*EA, so the length a real cable would fold away stays "
        "accounted for and the box scheme keeps a finite axial wave speed; tension outputs never see it",
        lo=0.0,
        hi=1.0,
    )
    breaking_load: float = _spec(
        "N",
        "tension above which the simulator reports an ERROR on /diagnostics (rated breaking load; an "
        "assumption, the note gives none)",
        lo=0.0,
        lo_open=True,
        hi=1.0e8,
        at_once=True,
    )


@dataclass(frozen=True)
class SimParams:
    """Time stepping and the Newton-Raphson solver of the box scheme."""

    dt: float = _spec("s", "time step of the coupled model", lo=0.0, lo_open=True, hi=10.0)
    theta: float = _spec(
        "-",
        "time weighting of the box scheme on level k+1 (0.5: centred, second order, no dissipation; "
        "0.51-0.55 damps unresolved axial modes)",
        lo=0.5,
        hi=1.0,
    )
    newton_tolerance: float = _spec(
        "-",
        "Newton convergence: scaled update and scaled residual both below this (velocities in m/s, "
        "angles in rad, strain in units of 1e-3)",
        lo=0.0,
        lo_open=True,
        hi=1.0e-2,
    )
    newton_max_iterations: int = _spec("-", "Newton iterations before a step is subdivided", lo=1, hi=100)
    max_subdivisions: int = _spec(
        "-", "times a failing step may be halved (recursively) before the solver gives up", lo=0, hi=20
    )
    position_correction_time: float = _spec(
        "s",
        "time constant of the feedback that keeps the integrated top node on the point it follows",
        lo=0.0,
        lo_open=True,
        hi=1.0e4,
    )
    below_anchor: str = _spec(
        "-",
        "the ground policy, for a tether that reaches the ground level (ground.height): 'contact' (the tether "
        "lies on a unilateral ground, section ground; time in contact and grounded length are reported), "
        "'fail' (no ground, as the note's model: stop with a clear error) or 'warn' (no ground: report when "
        "and how deep, carry on as the note's model would)",
        choices=("contact", "fail", "warn"),
    )


@dataclass(frozen=True)
class GroundParams:
    """The ground the tether may lie on (``sim.below_anchor: contact``): a flat, unilateral penalty contact.

    Per unit unstretched length of tether, at a node ``p`` below the ground level (penetration, m):
    normal force ``N = max(0, k_g r(p) + c_g p_dot s(p))`` with a smooth onset over ``onset``
    (``s`` rises from 0 to 1, ``r' = s``), and Coulomb friction ``-mu N tanh(x_dot / v_f)`` along the
    ground (x). Static deflection under the weight ``w`` per length: ``w/k_g + onset/2``; the contact
    surface lies that much above ``height``, so a resting tether lies at ``height`` (docs/model.md §1.4).
    """

    height: float = _spec(
        "m", "ground level relative to the anchor (z up): where a tether rests on the ground; the contact surface "
        "lies the static deflection above it (0: the anchor sits on the ground)", lo=-1.0e4, hi=0.0
    )
    normal_stiffness: float = _spec(
        "N/m^2", "normal stiffness k_g of the ground per metre of tether (N/m per m); static deflection w/k_g + "
        "onset/2",
        lo=0.0, lo_open=True, hi=1.0e9,
    )
    onset: float = _spec(
        "m", "penetration over which the normal stiffness and damping fade in smoothly (C2 onset)",
        lo=0.0, lo_open=True, hi=10.0,
    )
    damping_ratio: float = _spec(
        "-", "normal damping c_g as a fraction of critical, c_g = 2 zeta sqrt(k_g m); acts only while penetrating, "
        "never pulls", lo=0.0, hi=100.0,
    )
    friction_coefficient: float = _spec("-", "Coulomb friction coefficient mu along the ground", lo=0.0, hi=10.0)
    friction_velocity: float = _spec(
        "m/s", "regularisation velocity v_f of the friction, mu N tanh(x_dot/v_f) (no stiction below it)",
        lo=0.0, lo_open=True, hi=100.0,
    )


@dataclass(frozen=True)
class WinchParams:
    """The winch at the anchor: pays tether out or hauls it in at a commanded speed (docs/model.md §1.5).

    The drum's exit point is the anchor; the deployed (unstretched) length starts at ``tether.length``
    and stays within ``[min_length, max_length]``. Speeds are unstretched length per second, positive
    paying out (reel-out), negative hauling in.
    """

    min_length: float = _spec(
        "m", "shortest deployed unstretched length: hauling in stops there (brake engaged)", lo=0.0, lo_open=True,
        hi=1.0e5,
    )
    max_length: float = _spec(
        "m", "longest deployed unstretched length (the drum's capacity): paying out stops there (brake engaged)",
        lo=0.0, lo_open=True, hi=1.0e5,
    )
    max_speed: float = _spec(
        "m/s", "largest reel-out or haul-in speed; commands beyond it are clipped (with a warning)", lo=0.0,
        lo_open=True, hi=100.0,
    )
    max_acceleration: float = _spec(
        "m/s^2", "largest rate of change of the reel speed (the drive's torque limit); also the deceleration the "
        "winch uses to stop at a length limit or after a command timeout", lo=0.0, lo_open=True, hi=100.0,
    )
    drive: str = _spec(
        "-", "drive model: 'ideal' (the speed follows the command at the acceleration limit) or 'first_order' "
        "(it follows through a first-order lag of time_constant, as a drive's speed loop, within that limit)",
        choices=("ideal", "first_order"),
    )
    time_constant: float = _spec(
        "s", "time constant of the 'first_order' drive's speed response", lo=0.0, lo_open=True, hi=100.0,
    )
    command_timeout: float = _spec(
        "s", "a winch whose last valid command is older than this decelerates to rest and brakes (a lost "
        "controller must not keep paying out)", lo=0.0, lo_open=True, hi=1.0e4,
    )


@dataclass(frozen=True)
class EnvironmentParams:
    """Gravity."""

    gravity: float = _spec(
        "m/s^2", "gravitational acceleration g (0 switches weight and buoyancy off)", lo=0.0, hi=100.0
    )


@dataclass(frozen=True)
class AtmosphereParams:
    """Air density: ISA troposphere by altitude, or a fixed value."""

    model: str = _spec("-", "'isa' (standard atmosphere at each point's altitude) or 'fixed'", choices=("isa", "fixed"))
    density: float = _spec("kg/m^3", "air density when model is 'fixed'", lo=0.0, hi=10.0)
    anchor_altitude: float = _spec(
        "m", "altitude of the tether anchor above mean sea level (for the ISA)", lo=-500.0, hi=5000.0
    )


@dataclass(frozen=True)
class WindParams:
    """Mean wind: horizontal, along +x of the ground frame (downwind)."""

    speed: float = _spec(
        "m/s", "mean horizontal wind speed U (at profile_reference_height if a profile is used)", lo=0.0, hi=80.0
    )
    profile: str = _spec(
        "-",
        "'uniform' (the note: same speed at every height) or 'power_law' U(z) = U (z/z_ref)^a",
        choices=("uniform", "power_law"),
    )
    profile_exponent: float = _spec("-", "power-law exponent a", lo=0.0, hi=1.0)
    profile_reference_height: float = _spec(
        "m", "height above the anchor at which the power-law speed equals 'speed'", lo=0.0, lo_open=True, hi=1.0e4
    )
    profile_minimum_height: float = _spec(
        "m",
        "the power law is evaluated at max(z, this height): the anchor (z = 0) and points below it get a finite, "
        "positive speed",
        lo=0.0,
        lo_open=True,
        hi=1.0e3,
    )
    gusts_on_tether: bool = _spec(
        "-",
        "true: gusts and turbulence (a frozen field carried downwind) act on every tether node as well "
        "as on the hull; false: on the hull only (the tether sees the mean wind)",
    )


@dataclass(frozen=True)
class GustParams:
    """The one-cosine discrete gust (Eq. 24): vertical, a frozen pattern carried by the mean wind."""

    speed: float = _spec("m/s", "peak vertical gust speed U_de; positive is an up-gust", lo=-50.0, hi=50.0)
    length: float = _spec("m", "gust length H (penetration distance from onset to end)", lo=0.0, lo_open=True, hi=1.0e5)
    start: float = _spec("s", "time at which the gust front reaches the hull (its onset at the hull)", lo=0.0, hi=1.0e6)


@dataclass(frozen=True)
class TurbulenceParams:
    """Von Karman turbulence (MIL-HDBK-1797 form), synthesised by Veers' sum of cosines."""

    sigma: float = _spec("m/s", "target intensity sigma_w: standard deviation of the vertical gust", lo=0.0, hi=20.0)
    scale: float = _spec("m", "vertical scale length L_w (762 m = 2500 ft)", lo=0.0, lo_open=True, hi=1.0e5)
    seed: int = _spec("-", "seed of the random phases", lo=0, hi=2**63 - 1)
    duration: float = _spec(
        "s",
        "length of one synthesised record; its harmonics 2 pi k / duration are the frequencies",
        lo=0.0,
        lo_open=True,
        hi=1.0e6,
    )
    frequency_min: float = _spec("Hz", "lowest synthesised frequency (the band's lower edge)", lo=0.0, hi=100.0)
    frequency_max: float = _spec(
        "Hz", "highest synthesised frequency (the band's upper edge)", lo=0.0, lo_open=True, hi=100.0
    )
    longitudinal: bool = _spec("-", "also synthesise along-wind turbulence (the note: off)")
    longitudinal_sigma: float = _spec("m/s", "intensity sigma_u of the along-wind component", lo=0.0, hi=20.0)
    longitudinal_scale: float = _spec("m", "along-wind scale length L_u", lo=0.0, lo_open=True, hi=1.0e5)


@dataclass(frozen=True)
class HullParams:
    """The hull as a rigid body (Table 2 of the note) and the positions the note does not give.

    Positions are measured from the nose: ``*_aft`` along the hull axis, positive AFT of the nose;
    ``*_below`` normal to the axis, positive DOWN (body +z). See docs/hull_derivation.md.
    """

    weight: float = _spec("kg", "mass whose weight W g acts at the centre of gravity (Table 2: 990)", lo=0.0, hi=1.0e6)
    buoyancy: float = _spec(
        "kg",
        "buoyancy B as a mass, force B g at the centre of buoyancy; constant whatever the density (1450)",
        lo=0.0,
        hi=1.0e6,
    )
    added_mass_model: str = _spec(
        "-",
        "'single': 'mass' on both body axes (the note); 'separate': mass_axial and mass_normal, with the "
        "Kirchhoff cross terms (m_z q w, m_x q u, Munk moment (m_x - m_z) u w) they imply",
        choices=("single", "separate"),
    )
    mass: float = _spec(
        "kg",
        "inertial mass including added mass, both axes, when added_mass_model is 'single' (Table 2: 1640)",
        lo=0.0,
        lo_open=True,
        hi=1.0e6,
    )
    mass_axial: float = _spec(
        "kg", "inertial mass m_x along the hull axis incl. added mass ('separate' only)", lo=0.0, lo_open=True, hi=1.0e6
    )
    mass_normal: float = _spec(
        "kg",
        "inertial mass m_z normal to the hull axis incl. added mass ('separate' only)",
        lo=0.0,
        lo_open=True,
        hi=1.0e6,
    )
    pitch_inertia: float = _spec(
        "kg m^2",
        "pitch inertia I_yy about the mass centre incl. added inertia (Table 2: 160700)",
        lo=0.0,
        lo_open=True,
        hi=1.0e9,
    )
    volume: float = _spec(
        "m^3", "hull volume V; aerodynamic reference area S = V^(2/3)", lo=0.0, lo_open=True, hi=1.0e7
    )
    length: float = _spec("m", "hull length, the aerodynamic reference length C", lo=0.0, lo_open=True, hi=1.0e3)
    diameter: float = _spec("m", "maximum hull diameter (geometry checks only)", lo=0.0, lo_open=True, hi=1.0e3)
    cg_aft: float = _spec("m", "centre of gravity: distance aft of the nose along the axis", lo=-1.0e3, hi=1.0e3)
    cg_below: float = _spec("m", "centre of gravity: distance below the hull axis", lo=-1.0e3, hi=1.0e3)
    cm_aft: float = _spec(
        "m",
        "mass centre (body-axis origin, centre of the inertia incl. added mass): distance aft of the nose",
        lo=-1.0e3,
        hi=1.0e3,
    )
    cm_below: float = _spec("m", "mass centre: distance below the hull axis", lo=-1.0e3, hi=1.0e3)
    cb_aft: float = _spec("m", "centre of buoyancy: distance aft of the nose", lo=-1.0e3, hi=1.0e3)
    cb_below: float = _spec("m", "centre of buoyancy: distance below the hull axis", lo=-1.0e3, hi=1.0e3)
    ct_aft: float = _spec("m", "confluence (tether attachment) point: distance aft of the nose", lo=-1.0e3, hi=1.0e3)
    ct_below: float = _spec("m", "confluence point: distance below the hull axis", lo=-1.0e3, hi=1.0e3)


@dataclass(frozen=True)
class AeroParams:
    """Hull aerodynamics (Eqs. 11-15): forces at the nose, alpha in degrees in the fits.

    C_N = cn_0 + cn_alpha a, C_A = ca_0 + ca_alpha a + ca_alpha2 a^2, C_M0 = cm0_0 + cm0_alpha a (a in deg);
    outside [alpha_min, alpha_max] the coefficients hold their end values.
    """

    cn_0: float = _spec("-", "normal-force coefficient at alpha = 0 (N along body +z, down)", lo=-10.0, hi=10.0)
    cn_alpha: float = _spec("1/deg", "normal-force slope dC_N/dalpha", lo=-10.0, hi=10.0)
    ca_0: float = _spec(
        "-", "axial-force coefficient at alpha = 0 (A along body +x; negative is drag)", lo=-10.0, hi=10.0
    )
    ca_alpha: float = _spec("1/deg", "axial-force coefficient, linear term", lo=-10.0, hi=10.0)
    ca_alpha2: float = _spec("1/deg^2", "axial-force coefficient, quadratic term", lo=-10.0, hi=10.0)
    cm0_0: float = _spec(
        "-", "pitching-moment coefficient about the nose at alpha = 0 (positive nose-up)", lo=-10.0, hi=10.0
    )
    cm0_alpha: float = _spec("1/deg", "pitching-moment slope about the nose", lo=-10.0, hi=10.0)
    alpha_min: float = _spec("deg", "lower end of the trusted alpha range (held below it)", lo=-90.0, hi=0.0)
    alpha_max: float = _spec("deg", "upper end of the trusted alpha range (held above it)", lo=0.0, hi=90.0)
    rate_terms: str = _spec(
        "-",
        "pitch-rate aerodynamics added to the static fits: 'none' (the note: none) or 'fins' (the tail's "
        "normal force from its incidence change q l_f / V: Z_q = -rho/2 V S_f,eff a_f l_f, M_q = -rho/2 V "
        "S_f,eff a_f l_f^2 about the mass centre; docs/hull_derivation.md section 4a)",
        choices=("none", "fins"),
    )
    fin_area: float = _spec(
        "m^2",
        "planform area of all tail fins together ('fins' only); n >= 3 equally spaced fins act in pitch "
        "with half of it (sum of cos^2 of their dihedral angles = n/2)",
        lo=0.0,
        hi=1.0e5,
    )
    fin_lift_slope: float = _spec(
        "1/rad",
        "lift-curve slope a_f of a pair of opposite fins on their own area ('fins' only; low-aspect-ratio "
        "estimate, docs/hull_derivation.md section 4a)",
        lo=0.0,
        hi=6.3,
    )
    fin_efficiency: float = _spec(
        "-",
        "fin efficiency factor eta_f: the hull's interference and boundary layer on the fins' lift ('fins' only)",
        lo=0.0,
        hi=2.0,
    )
    fin_aft: float = _spec(
        "m",
        "station of the fins' aerodynamic centre (where their normal force acts): distance aft of the nose",
        lo=-1.0e3,
        hi=1.0e3,
    )


@dataclass(frozen=True)
class Params:
    """The whole parameter tree."""

    tether: TetherParams
    sim: SimParams
    ground: GroundParams
    environment: EnvironmentParams
    atmosphere: AtmosphereParams
    wind: WindParams
    gust: GustParams
    turbulence: TurbulenceParams
    hull: HullParams
    aero: AeroParams
    winch: WinchParams


# --------------------------------------------------------------------------------------------
# Loading and validation
# --------------------------------------------------------------------------------------------

_CONFIG_NAME = "kari_32m.yaml"


def default_config_path() -> Path:
    """The shipped default parameter file, ``config/kari_32m.yaml``.

    Looked for, in order: ``$TETHER_SIM_CONFIG_DIR``, the source tree (editable installs and
    checkouts), ``<prefix>/share/tether_sim/config`` (pip and colcon installs).
    """
    candidates = []
    env_dir = os.environ.get("TETHER_SIM_CONFIG_DIR")
    if env_dir:
        candidates.append(Path(env_dir) / _CONFIG_NAME)
    candidates.append(Path(__file__).resolve().parent.parent / "config" / _CONFIG_NAME)
    candidates.append(Path(sys.prefix) / "share" / "tether_sim" / "config" / _CONFIG_NAME)
    for path in candidates:
        if path.is_file():
            return path
    raise ParameterError(
        "cannot find the default parameter file " + _CONFIG_NAME + "; looked in "
        + ", ".join(str(p.parent) for p in candidates)
    )


@functools.cache
def _type_hints(cls: type) -> dict[str, Any]:
    """``typing.get_type_hints(cls)``, once per class: the annotations are strings (``from __future__
    import annotations``), and evaluating them for every section of every load cost a node's start ~10 ms.
    The dictionary is shared: read it, do not change it."""
    return typing.get_type_hints(cls)


def _section_types() -> dict[str, type]:
    return dict(_type_hints(Params))


def _read_ros_parameters(path: Path) -> dict[str, Any]:
    """The ``ros__parameters`` mapping of a ROS 2 parameter file (first node entry that has one)."""
    try:
        with open(path, encoding="utf-8") as stream:
            document = yaml_load(stream.read())
    except OSError as exc:
        raise ParameterError(f"cannot read parameter file {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ParameterError(f"parameter file {path} is not valid YAML: {exc}") from None
    if not isinstance(document, Mapping):
        raise ParameterError(f"parameter file {path}: expected a mapping '<node>: ros__parameters: ...'")
    for node_name, node_entry in document.items():
        if isinstance(node_entry, Mapping) and "ros__parameters" in node_entry:
            parameters = node_entry["ros__parameters"]
            if not isinstance(parameters, Mapping):
                raise ParameterError(f"parameter file {path}: '{node_name}.ros__parameters' is not a mapping")
            return dict(parameters)
    raise ParameterError(f"parameter file {path}: no 'ros__parameters' entry (ROS 2 parameter-file format)")


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mapping -> {'section.key': value} (the dotted names ROS gives nested parameters)."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, dotted + "."))
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            flat.update(flatten(dataclasses.asdict(value), dotted + "."))
        else:
            flat[dotted] = value
    return flat


RANGE_KINDS: dict[type, str] = {
    float: "a number",
    int: "an integer",
    bool: "true or false",
    str: "a string",
    list: "a list of strings",
}
"""What each kind of value is called in a range text (``kind`` of :func:`check_value`)."""


def range_text(
    kind: type,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: Sequence[str] | None = None,
) -> str:
    """The allowed values as the parameter table and the error messages write them.

    ``'a number in (0, 80]'``, ``'an integer in [3, 100000]'``, ``"one of 'isa', 'fixed'"``,
    ``'true or false'``; an open end is ``(`` or ``)``, a missing bound ``-inf`` or ``inf``.
    """
    if choices:
        return "one of " + ", ".join(repr(c) for c in choices)
    name = RANGE_KINDS[kind]
    if kind not in (float, int):
        return name
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    lo_text = "-inf" if lo is None else f"{lo:g}"
    hi_text = "inf" if hi is None else f"{hi:g}"
    return f"{name} in {left}{lo_text}, {hi_text}{right}"


def _inside(value: Any, lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> Any:
    """``lo <= value <= hi`` (open ends strict), elementwise for arrays; NaN is never inside."""
    above = True if lo is None else (value > lo if lo_open else value >= lo)
    below = True if hi is None else (value < hi if hi_open else value <= hi)
    return above & below


def check_value(
    name: str,
    value: Any,
    kind: type = float,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: Sequence[str] | None = None,
    *,
    unit: str = "",
    error: type[ValueError] = ParameterError,
) -> Any:
    """``value`` converted to ``kind``, or ``error`` naming ``name``, the value and the allowed range.

    The one range check of the project: the parameter table (:meth:`ParameterSpec.check`), the
    nodes' own parameters (:class:`tether_sim_ros.parameters.NodeParameter`) and the plausibility
    limits of the wind models (:mod:`tether_sim.wind.limits`) all call it. ``kind``: float (any
    finite real number, ints included), int (an integer, or a float with an integral value), bool,
    str (one of ``choices`` if given) or list (a list of strings; None is the empty list). ``unit``
    (if given) follows the range in the message: ``"x = 20000000.0: expected a number in [-1e+07, 1e+07] m"``.
    The message is one line: ``"wind.speed = 500.0: expected a number in [0, 80]"``.
    """
    def bad(shown: Any = value) -> ValueError:
        # the range text only for the message: formatting it for every good value costs microseconds
        # on paths that check at every step (the wind models' limits)
        allowed = range_text(kind, lo, hi, lo_open, hi_open, choices) + (f" {unit}" if unit else "")
        return error(f"{name} = {shown!r}: expected {allowed}")

    if kind is bool:
        if not isinstance(value, bool):
            raise bad()
        return value
    if kind is str:
        if not isinstance(value, str) or (choices and value not in choices):
            raise bad()
        return value
    if kind is list:
        if value is None:
            return []
        if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
            raise bad()
        items = list(value)
        if not all(isinstance(item, str) for item in items):
            raise bad()
        return items
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise bad()
    if kind is int:
        if not isinstance(value, numbers.Integral):
            if not (math.isfinite(value) and float(value).is_integer()):
                raise bad()
        number: int | float = int(value)
    else:
        number = float(value)
        if not math.isfinite(number):
            raise bad(number)
    if not _inside(number, lo, hi, lo_open, hi_open):
        raise bad(number)
    return number


def check_values(
    name: str,
    values: Any,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    *,
    unit: str = "",
    error: type[ValueError] = ParameterError,
) -> NDArray[np.float64]:
    """:func:`check_value` (kind float) of every element of an array: the float array, or ``error``
    naming the first bad element and its index (``"x = nan (at index (1,)): expected ..."``)."""
    def allowed() -> str:  # only for a message (see check_value)
        return range_text(float, lo, hi, lo_open, hi_open) + (f" {unit}" if unit else "")

    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{name} = {values!r}: expected real numbers, each {allowed()}") from None
    good = np.isfinite(array) & _inside(array, lo, hi, lo_open, hi_open)
    if not np.all(good):
        index = tuple(int(i) for i in np.argwhere(~good)[0])
        where = f" (at index {index})" if array.ndim else ""
        raise error(f"{name} = {float(array[index])!r}{where}: expected {allowed()}")
    return array


def _build_section(name: str, cls: type, values: Mapping[str, Any], where: str) -> Any:
    if not isinstance(values, Mapping):
        raise ParameterError(f"{name}: expected a mapping of parameters{where}")
    hints = _type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}
    for key in values:
        if key not in known:
            raise ParameterError(
                f"{name}.{key}: unknown parameter{where}; {name} has " + ", ".join(sorted(known))
            )
    kwargs = {}
    for key, spec in known.items():
        dotted = f"{name}.{key}"
        if key not in values:
            raise ParameterError(f"{dotted}: missing{where}")
        meta = spec.metadata
        kwargs[key] = check_value(
            dotted, values[key], hints[key], meta["lo"], meta["hi"], meta["lo_open"], meta["hi_open"], meta["choices"]
        )
    return cls(**kwargs)


def _deep_merge(base: dict[str, Any], overlay: Mapping[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = _deep_merge(dict(merged[key]), value)
        else:
            merged[key] = value
    return merged


def params_from_tree(tree: Mapping[str, Any], where: str = "") -> Params:
    """Validate a nested ``{section: {key: value}}`` mapping into :class:`Params`."""
    sections = _section_types()
    for name in tree:
        if name not in sections:
            raise ParameterError(f"{name}: unknown parameter section{where}; sections are " + ", ".join(sections))
    built = {}
    for name, cls in sections.items():
        if name not in tree:
            raise ParameterError(f"{name}: missing parameter section{where}")
        built[name] = _build_section(name, cls, tree[name], where)
    _check_winch_lengths(built["winch"], where)
    return Params(**built)


def _check_winch_lengths(winch: WinchParams, where: str) -> None:
    """The winch's length limits must be a range: min_length < max_length. (``tether.length`` may lie outside
    it, a study of a shorter or longer tether: the winch then only moves towards the range.)"""
    if not winch.min_length < winch.max_length:
        raise ParameterError(
            f"winch.min_length = {winch.min_length:g} m, winch.max_length = {winch.max_length:g} m{where}: "
            "expected min_length < max_length"
        )


def parse_override(text: str) -> tuple[str, Any]:
    """``'tether.length=900'`` -> ``('tether.length', 900)``; the value is read as YAML."""
    if "=" not in text:
        raise ParameterError(f"override {text!r}: expected key=value, e.g. tether.elastic_modulus=5e9")
    key, raw = text.split("=", 1)
    key = key.strip()
    try:
        value = yaml_load(raw) if raw.strip() else raw
    except yaml.YAMLError:
        value = raw
    return key, value


def _apply_flat(tree: dict[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    tree = _deep_merge({}, tree)
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        if len(parts) != 2:
            raise ParameterError(f"{dotted}: expected section.key, e.g. tether.length")
        section, key = parts
        if section not in tree or not isinstance(tree[section], Mapping):
            raise ParameterError(f"{dotted}: unknown parameter section {section!r}")
        tree[section] = dict(tree[section])
        tree[section][key] = value
    return tree


def load_params(
    path: str | os.PathLike[str] | None = None,
    overrides: Mapping[str, Any] | Iterable[str] = (),
) -> Params:
    """Load and validate parameters.

    The default file ``config/kari_32m.yaml`` is read first; ``path`` (if given) is laid over it,
    so a preset only needs the keys it changes; then ``overrides`` (``{'tether.length': 900}`` or
    ``['tether.length=900']``).
    """
    base_path = default_config_path()
    tree = _read_ros_parameters(base_path)
    if path is not None and Path(path).resolve() != base_path.resolve():
        tree = _deep_merge(tree, _read_ros_parameters(Path(path)))
    if not isinstance(overrides, Mapping):
        overrides = dict(parse_override(item) for item in overrides)
    tree = _apply_flat(tree, overrides)
    where = f" (in {path})" if path is not None else ""
    return params_from_tree(tree, where)


def differences(params: Params, base: Params | None = None) -> dict[str, Any]:
    """The dotted keys whose values in ``params`` differ from ``base`` (default: the shipped defaults),
    with their values: what ``with_overrides(base, ...)`` needs to rebuild ``params`` exactly."""
    base = load_params() if base is None else base
    ours = {name: flatten(dataclasses.asdict(getattr(params, name)), f"{name}.") for name in _section_types()}
    theirs = {name: flatten(dataclasses.asdict(getattr(base, name)), f"{name}.") for name in _section_types()}
    return {key: value for name in ours for key, value in ours[name].items() if theirs[name].get(key) != value}


def override_text(key: str, value: Any) -> str:
    """``key=value`` that :func:`parse_override` reads back as ``value`` exactly (floats by ``repr``)."""
    if isinstance(value, bool):
        shown = "true" if value else "false"
    elif isinstance(value, float):
        shown = repr(value)
    elif isinstance(value, (list, tuple)):
        shown = "[" + ", ".join(str(v) for v in value) + "]"
    else:
        shown = str(value)
    return f"{key}={shown}"


def with_overrides(params: Params, overrides: Mapping[str, Any]) -> Params:
    """A copy of ``params`` with dotted keys replaced, validated like a file."""
    tree = {name: dataclasses.asdict(getattr(params, name)) for name in _section_types()}
    return params_from_tree(_apply_flat(tree, overrides))


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of the table: for the table of docs/parameters.md, the ROS parameter descriptors and every check.

    ``lo``/``hi`` (open ends with ``lo_open``/``hi_open``) bound numbers, ``choices`` strings;
    ``allowed`` is the range as text (:func:`range_text`). :meth:`check` is the check the loader,
    the nodes and the wind models apply to a value of this parameter.
    """

    name: str
    kind: type
    unit: str
    doc: str
    allowed: str
    lo: float | None
    hi: float | None
    choices: tuple[str, ...] | None
    lo_open: bool = False
    hi_open: bool = False
    at_once: bool = False

    @property
    def applies(self) -> str:
        """When a running simulator applies a change: ``'at once'`` or ``'at ~/reset'`` (``_spec``'s ``at_once``)."""
        return "at once" if self.at_once else "at ~/reset"

    def check(self, value: Any) -> Any:
        """``value`` converted to this parameter's kind, or :class:`ParameterError` naming the key and the range."""
        return check_value(self.name, value, self.kind, self.lo, self.hi, self.lo_open, self.hi_open, self.choices)


def parameter_specs() -> list[ParameterSpec]:
    """Every parameter of the tree, in declaration order."""
    return list(_spec_table().values())


def parameter_spec(name: str) -> ParameterSpec:
    """The spec of the dotted key ``name`` (e.g. ``'wind.speed'``); KeyError naming it if there is none."""
    try:
        return _spec_table()[name]
    except KeyError:
        raise KeyError(f"{name}: not a parameter of the table") from None


@functools.cache
def _spec_table() -> dict[str, ParameterSpec]:
    specs = {}
    for section, cls in _section_types().items():
        hints = _type_hints(cls)
        for f in dataclasses.fields(cls):
            meta = f.metadata
            kind = hints[f.name]
            specs[f"{section}.{f.name}"] = ParameterSpec(
                name=f"{section}.{f.name}",
                kind=kind,
                unit=meta["unit"],
                doc=meta["doc"],
                allowed=range_text(kind, meta["lo"], meta["hi"], meta["lo_open"], meta["hi_open"], meta["choices"]),
                lo=meta["lo"],
                hi=meta["hi"],
                choices=meta["choices"],
                lo_open=meta["lo_open"],
                hi_open=meta["hi_open"],
                at_once=meta["at_once"],
            )
    return specs
