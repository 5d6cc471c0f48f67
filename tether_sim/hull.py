"""The hull (aerostat) as a longitudinal rigid body: aerodynamics, equations of motion, trim.

ROS-free and pure: every function takes the hull state and its inputs and returns numbers; the
coupled step (system.py) owns time. The derivation, the axes and every sign are written out in
``docs/hull_derivation.md``; the names below follow it.

Frames (the project's conventions):

* **ground** (the cable frame): ``X`` downwind, ``Z`` up, origin at the tether anchor.
* **body**, at the mass centre CM: ``x`` forward along the hull axis towards the nose, ``z`` down
  (body ``y`` is then ground ``Y``, the right wing of a hull facing into the wind). At zero pitch
  the nose points along ground ``-X``. Pitch ``theta`` is the rotation about ``y`` from that
  attitude, positive nose-up, so the nose direction in ground axes is ``(-cos theta, sin theta)``.

Hull state (6 numbers, axis 0 of an array): ground position of the mass centre ``X, Z`` (m),
pitch ``theta`` (rad), body velocity ``u, w`` (m/s, of the mass centre, inertial) and pitch rate
``q`` (rad/s, nose-up positive).

Positions on the hull come from the configuration, measured from the nose: ``*_aft`` along the
axis, positive aft; ``*_below`` normal to it, positive down (body +z). Internally they become
body-axis vectors from the mass centre: ``(-(aft - cm_aft), below - cm_below)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from dataclasses import replace as dataclasses_replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from .atmosphere import air_density
from .params import AeroParams, HullParams, ParameterError, Params, TetherParams, load_params, with_overrides

__all__ = [
    "NOTE_MEAN_REACTIONS",
    "NOTE_WINDS",
    "PLAUSIBLE_BOX",
    "CalibrationRow",
    "GeometryStudy",
    "HullJacobian",
    "HullModel",
    "HullTrim",
    "aero_coefficients",
    "air_data",
    "body_to_ground",
    "calibration_study",
    "confluence_point",
    "confluence_point_jacobian",
    "confluence_sweep",
    "format_study",
    "format_sweep",
    "hull_derivative",
    "hull_jacobian",
    "implied_pitch_windows",
    "mass_centre",
    "pitch_balance",
    "plausible_geometry_search",
    "published_mean_reaction",
    "study_geometry",
    "trim",
    "trim_at_altitude",
    "zero_wind_pitch",
]

_DEG = 180.0 / math.pi

# ---------------------------------------------------------------------------------------------
# The model's numbers
# ---------------------------------------------------------------------------------------------


def _body_vector(aft: float, below: float, cm_aft: float, cm_below: float) -> tuple[float, float]:
    """Body-axis vector (x forward, z down) from the mass centre to a point given from the nose."""
    return (-(aft - cm_aft), below - cm_below)


@dataclass(frozen=True)
class HullModel:
    """Everything the hull equations need, precomputed once from the parameters (SI units).

    Lever arms are body-axis vectors ``(x forward, z down)`` in metres from the mass centre CM.
    Build it with :meth:`from_params`; it is immutable and cheap to pass around.
    """

    gravity: float  #: m/s^2
    weight: float  #: kg, acts at the CG
    buoyancy: float  #: kg, acts at the CB
    mass_x: float  #: kg, inertial mass along body x (incl. added mass)
    mass_z: float  #: kg, inertial mass along body z (incl. added mass)
    inertia: float  #: kg m^2, I_yy about the CM (incl. added inertia)
    area: float  #: m^2, S = V^(2/3)
    length: float  #: m, reference length C = hull length
    r_nose: tuple[float, float]  #: m, nose from CM (where A and N act, M0 is referred)
    r_cg: tuple[float, float]  #: m, centre of gravity from CM
    r_cb: tuple[float, float]  #: m, centre of buoyancy from CM
    r_ct: tuple[float, float]  #: m, confluence point from CM
    cn: tuple[float, float]  #: C_N = cn[0] + cn[1] a   (a in deg)
    ca: tuple[float, float, float]  #: C_A = ca[0] + ca[1] a + ca[2] a^2
    cm: tuple[float, float]  #: C_M0 = cm[0] + cm[1] a
    alpha_min: float  #: deg, trusted range of the fits; held outside
    alpha_max: float  #: deg

    @classmethod
    def from_sections(cls, hull: HullParams, aero: AeroParams, gravity: float) -> HullModel:
        """Build from the ``hull`` and ``aero`` parameter sections and the gravity ``g`` (m/s^2)."""
        if not aero.alpha_min < aero.alpha_max:
            raise ParameterError(
                f"aero.alpha_min = {aero.alpha_min!r} must be below aero.alpha_max = {aero.alpha_max!r}"
            )
        if hull.added_mass_model == "single":
            mass_x = mass_z = hull.mass
        else:
            mass_x, mass_z = hull.mass_axial, hull.mass_normal

        def vec(aft: float, below: float) -> tuple[float, float]:
            return _body_vector(aft, below, hull.cm_aft, hull.cm_below)

        return cls(
            gravity=gravity,
            weight=hull.weight,
            buoyancy=hull.buoyancy,
            mass_x=mass_x,
            mass_z=mass_z,
            inertia=hull.pitch_inertia,
            area=hull.volume ** (2.0 / 3.0),
            length=hull.length,
            r_nose=vec(0.0, 0.0),
            r_cg=vec(hull.cg_aft, hull.cg_below),
            r_cb=vec(hull.cb_aft, hull.cb_below),
            r_ct=vec(hull.ct_aft, hull.ct_below),
            cn=(aero.cn_0, aero.cn_alpha),
            ca=(aero.ca_0, aero.ca_alpha, aero.ca_alpha2),
            cm=(aero.cm0_0, aero.cm0_alpha),
            alpha_min=aero.alpha_min,
            alpha_max=aero.alpha_max,
        )

    @classmethod
    def from_params(cls, params: Params) -> HullModel:
        """Build from the whole parameter tree."""
        return cls.from_sections(params.hull, params.aero, params.environment.gravity)

    @property
    def net_lift(self) -> float:
        """(B - W) g in newtons: the static lift of the hull alone (the zero-wind top tension)."""
        return (self.buoyancy - self.weight) * self.gravity


def mass_centre(hull: HullParams) -> tuple[float, float]:
    """Mass centre ``(aft, below)`` in m from the nose for the 'single' mass model.

    The hull's own mass (``weight``, 990 kg) sits at the CG; the rest of the inertial mass
    (``mass - weight``: lifting gas, ballonet air and the added mass of the surrounding air) is
    distributed with the envelope volume, so its centre is the volume centroid, the CB. This is how
    the shipped ``cm_aft``/``cm_below`` were computed (docs/hull_derivation.md, section 3).
    """
    rest = hull.mass - hull.weight
    aft = (hull.weight * hull.cg_aft + rest * hull.cb_aft) / hull.mass
    below = (hull.weight * hull.cg_below + rest * hull.cb_below) / hull.mass
    return aft, below


# ---------------------------------------------------------------------------------------------
# Frames
# ---------------------------------------------------------------------------------------------


def _rotate(c: Any, s: Any, a: Any, b: Any, inverse: bool) -> tuple[Any, Any]:
    """The one definition of the body <-> ground rotation, from cos/sin of the pitch.

    Body unit vectors in ground components: x_b = (-c, s), z_b = (-s, -c). So a body vector
    (a, b) = a x_b + b z_b has ground components (-c a - s b, s a - c b); the inverse is the
    transpose (projections on x_b and z_b).
    """
    if inverse:
        return -c * a + s * b, -s * a - c * b
    return -c * a - s * b, s * a - c * b


def body_to_ground(theta: ArrayLike, a: ArrayLike, b: ArrayLike, *, inverse: bool = False) -> tuple[Any, Any]:
    """Rotate a vector between hull body axes and the ground frame.

    ``inverse=False``: ``(a, b)`` are body components ``(x forward, z down)``; returns ground
    ``(X downwind, Z up)``. ``inverse=True``: ``(a, b)`` are ground ``(X, Z)``; returns body
    ``(x, z)``. ``theta`` is the pitch in rad (nose-up positive); arrays broadcast. Units are
    whatever the vector carries.
    """
    theta = np.asarray(theta, dtype=float)
    return _rotate(np.cos(theta), np.sin(theta), np.asarray(a, dtype=float), np.asarray(b, dtype=float), inverse)


# ---------------------------------------------------------------------------------------------
# Aerodynamics
# ---------------------------------------------------------------------------------------------


def _clip_scalar(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def aero_coefficients(alpha_deg: ArrayLike, model: HullModel) -> tuple[Any, Any, Any]:
    """``(C_N, C_A, C_M0)`` at angle of attack ``alpha_deg`` (degrees), Eqs. 13-15.

    ``C_N``: normal force along body +z (down; negative is lift). ``C_A``: axial force along body
    +x (negative is drag). ``C_M0``: pitching moment about the nose, positive nose-up, referred to
    ``q0 S C``. Outside ``[alpha_min, alpha_max]`` the end values are held: the fits come from
    small-angle tests and ``C_A`` would otherwise turn into thrust beyond about +19 / -21 deg.
    """
    a = np.clip(np.asarray(alpha_deg, dtype=float), model.alpha_min, model.alpha_max)
    return _poly(model, a)


def _poly(model: HullModel, a: Any) -> tuple[Any, Any, Any]:
    cn0, cn1 = model.cn
    ca0, ca1, ca2 = model.ca
    cm0, cm1 = model.cm
    return cn0 + cn1 * a, ca0 + (ca1 + ca2 * a) * a, cm0 + cm1 * a


def air_data(state: ArrayLike, wind: ArrayLike) -> tuple[Any, Any, Any, Any]:
    """``(alpha, airspeed, u_rel, w_rel)`` of the hull (Eqs. 19-21).

    ``state``: the 6 hull states (axis 0). ``wind``: air velocity at the hull in the ground frame,
    ``(W_X, W_Z)`` m/s (``W_Z > 0`` is an up-gust). ``u_rel, w_rel`` are the body-axis components
    of the hull's velocity relative to the air; ``alpha = atan2(w_rel, u_rel)`` in rad and the
    airspeed ``U`` in m/s. A hull at rest in a horizontal wind has ``alpha = theta``; an up-gust
    raises ``alpha``.
    """
    state = np.asarray(state, dtype=float)
    wind = np.asarray(wind, dtype=float)
    theta, u, w = state[2], state[3], state[4]
    wu, ww = body_to_ground(theta, wind[0], wind[1], inverse=True)
    ur, wr = u - wu, w - ww
    return np.arctan2(wr, ur), np.hypot(ur, wr), ur, wr


# ---------------------------------------------------------------------------------------------
# Equations of motion
# ---------------------------------------------------------------------------------------------


class _Scalar:
    """Math namespace for the fast scalar path (plain floats: ~10x cheaper than numpy scalars)."""

    cos = staticmethod(math.cos)
    sin = staticmethod(math.sin)
    atan2 = staticmethod(math.atan2)
    clip = staticmethod(_clip_scalar)


class _Array:
    """Math namespace for the broadcast array path."""

    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)
    atan2 = staticmethod(np.arctan2)
    clip = staticmethod(np.clip)


def _loads(
    m: HullModel, th: Any, u: Any, w: Any, wx: Any, wz: Any, rho: Any, xp: type
) -> tuple[Any, Any, Any, Any, Any, Any, Any]:
    """Body-axis force ``(X, Z)`` (N) and moment ``M`` about the CM (N m) of aero, weight, buoyancy.

    Returns ``(c, s, A, N, X, Z, M)``: ``c, s`` the cos/sin of the pitch (reused by the caller),
    ``A, N`` the aerodynamic axial and normal forces alone.
    Moments use ``(r x F)_y = r_z F_x - r_x F_z`` (positive nose-up) with ``r`` from the CM.
    """
    c, s = xp.cos(th), xp.sin(th)
    wu, ww = _rotate(c, s, wx, wz, True)  # the wind in body axes
    ur, wr = u - wu, w - ww  # hull velocity relative to the air (Eq. 19-20)
    a_deg = xp.clip(xp.atan2(wr, ur) * _DEG, m.alpha_min, m.alpha_max)
    cn, ca, cm = _poly(m, a_deg)
    qs = 0.5 * rho * (ur * ur + wr * wr) * m.area  # q0 S
    aa, nn, m0 = ca * qs, cn * qs, cm * qs * m.length  # A, N at the nose; M0 about the nose
    wg, bg = m.weight * m.gravity, m.buoyancy * m.gravity
    # gravity (0, -W g) and buoyancy (0, +B g) in ground axes, in body axes:
    gx, gz = -wg * s, wg * c
    bx, bz = bg * s, -bg * c
    (nx, nz), (gxr, gzr), (bxr, bzr) = m.r_nose, m.r_cg, m.r_cb
    fx = aa + gx + bx
    fz = nn + gz + bz
    mom = m0 + (nz * aa - nx * nn) + (gzr * gx - gxr * gz) + (bzr * bx - bxr * bz)
    return c, s, aa, nn, fx, fz, mom


def _is_scalar(*arrays: Any) -> bool:
    return all(np.ndim(a) == (1 if i < 3 else 0) for i, a in enumerate(arrays))


def _floats(v: Any) -> list[float]:
    return v.tolist() if isinstance(v, np.ndarray) else [float(x) for x in v]


def hull_derivative(
    state: ArrayLike, wind: ArrayLike, rho: ArrayLike, tether_force: ArrayLike, model: HullModel
) -> NDArray[np.float64]:
    """Time derivative of the 6 hull states (the equations of docs/hull_derivation.md, section 5).

    ``state``: ``(X, Z, theta, u, w, q)`` — ground position of the mass centre (m), pitch (rad,
    nose-up), body velocity of the mass centre (m/s; x forward, z down), pitch rate (rad/s).
    ``wind``: air velocity at the hull, ground frame ``(W_X, W_Z)`` m/s. ``rho``: air density at
    the hull, kg/m^3. ``tether_force``: the force of the tether ON the hull, ground frame
    ``(F_X, F_Z)`` N, acting at the confluence point (``-T_top (cos phi_top, sin phi_top)``).

    Returns ``(dX/dt, dZ/dt, dtheta/dt, du/dt, dw/dt, dq/dt)``. Shapes: the vectors on axis 0,
    with any trailing batch shape broadcasting (e.g. ``state`` (6, n), ``rho`` (n,)).
    Plain-float inputs take a scalar fast path (a few microseconds a call).
    """
    if _is_scalar(state, wind, tether_force, rho):
        _, _, th, u, w, q = _floats(state)
        wx, wz = _floats(wind)
        fxg, fzg = _floats(tether_force)
        return np.array(_derivative(model, th, u, w, q, wx, wz, float(rho), fxg, fzg, _Scalar))
    state = np.asarray(state, dtype=float)
    wind = np.asarray(wind, dtype=float)
    force = np.asarray(tether_force, dtype=float)
    out = _derivative(
        model, state[2], state[3], state[4], state[5], wind[0], wind[1], np.asarray(rho, float), force[0], force[1],
        _Array,
    )
    return np.stack(np.broadcast_arrays(*out))


def _derivative(
    m: HullModel, th: Any, u: Any, w: Any, q: Any, wx: Any, wz: Any, rho: Any, fxg: Any, fzg: Any, xp: type
) -> tuple[Any, ...]:
    c, s, _, _, fx, fz, mom = _loads(m, th, u, w, wx, wz, rho, xp)
    tx, tz = _rotate(c, s, fxg, fzg, True)  # tether force in body axes
    rtx, rtz = m.r_ct
    fx = fx + tx
    fz = fz + tz
    mom = mom + rtz * tx - rtx * tz
    mx, mz = m.mass_x, m.mass_z
    # Kirchhoff's equations in body axes (rotating frame): d(P)/dt + omega x P = F,
    # dH/dt + v x P = M, with P = (m_x u, m_z w), H = I q. For m_x = m_z they reduce to Newton's.
    du = (fx - mz * q * w) / mx
    dw = (fz + mx * q * u) / mz
    dq = (mom - (mx - mz) * u * w) / m.inertia
    dxg, dzg = _rotate(c, s, u, w, False)  # the mass centre's velocity in the ground frame
    return dxg, dzg, q, du, dw, dq


class HullJacobian(NamedTuple):
    """Partial derivatives of :func:`hull_derivative` (rows: the 6 derivatives)."""

    state: NDArray[np.float64]  #: (6, 6), w.r.t. (X, Z, theta, u, w, q)
    force: NDArray[np.float64]  #: (6, 2), w.r.t. the tether force (F_X, F_Z) on the hull, ground
    wind: NDArray[np.float64]  #: (6, 2), w.r.t. the wind (W_X, W_Z) at the hull, ground


def hull_jacobian(
    state: ArrayLike, wind: ArrayLike, rho: float, tether_force: ArrayLike, model: HullModel
) -> HullJacobian:
    """Analytic Jacobian of :func:`hull_derivative` at one state (for a monolithic Newton coupling).

    Same arguments as :func:`hull_derivative` (one state, not a batch). The coefficients' slopes are
    zero outside the trusted alpha range (the held end values); at zero airspeed the aerodynamic
    terms and their derivatives vanish (``q0 dalpha/du = -rho S w_rel / 2`` is regular there).
    """
    _, _, th, u, w, q = _floats(np.asarray(state, dtype=float))
    wx, wz = _floats(np.asarray(wind, dtype=float))
    fxg, fzg = _floats(np.asarray(tether_force, dtype=float))
    m = model
    c, s = math.cos(th), math.sin(th)
    wu, ww = _rotate(c, s, wx, wz, True)
    ur, wr = u - wu, w - ww
    a_raw = math.atan2(wr, ur) * _DEG
    a_deg = _clip_scalar(a_raw, m.alpha_min, m.alpha_max)
    inside = 1.0 if m.alpha_min < a_raw < m.alpha_max else 0.0
    cn, ca, cmo = _poly(m, a_deg)
    # slopes per radian of alpha
    dcn = inside * m.cn[1] * _DEG
    dca = inside * (m.ca[1] + 2.0 * m.ca[2] * a_deg) * _DEG
    dcm = inside * m.cm[1] * _DEG
    rs = rho * m.area
    # d(C qs)/d(ur), d(C qs)/d(wr) with qs = rho S V^2 / 2, dalpha/dur = -wr/V^2, dalpha/dwr = ur/V^2
    half = 0.5 * rs

    def grad(coef: float, slope: float, scale: float = 1.0) -> tuple[float, float]:
        return (scale * (coef * rs * ur - slope * half * wr), scale * (coef * rs * wr + slope * half * ur))

    da_ur, da_wr = grad(ca, dca)
    dn_ur, dn_wr = grad(cn, dcn)
    dm_ur, dm_wr = grad(cmo, dcm, m.length)
    # relative velocity w.r.t. theta, u, w and the wind
    dur_dth, dwr_dth = ww, -wu  # d(wu)/dth = -ww, d(ww)/dth = wu
    dur_dwx, dur_dwz = c, -s
    dwr_dwx, dwr_dwz = s, c
    nx, nz = m.r_nose
    gxr, gzr = m.r_cg
    bxr, bzr = m.r_cb
    rtx, rtz = m.r_ct
    wg, bg = m.weight * m.gravity, m.buoyancy * m.gravity
    tx, tz = _rotate(c, s, fxg, fzg, True)

    # Per unit change of (ur, wr): body X, Z and M (about the CM) of the aero loads
    def aero_rows(d_ur: float, d_wr: float) -> tuple[float, float, float]:
        da = da_ur * d_ur + da_wr * d_wr
        dn = dn_ur * d_ur + dn_wr * d_wr
        dm = dm_ur * d_ur + dm_wr * d_wr
        return da, dn, dm + nz * da - nx * dn

    ax_th, az_th, am_th = aero_rows(dur_dth, dwr_dth)
    ax_u, az_u, am_u = aero_rows(1.0, 0.0)
    ax_w, az_w, am_w = aero_rows(0.0, 1.0)
    ax_wx, az_wx, am_wx = aero_rows(dur_dwx, dwr_dwx)
    ax_wz, az_wz, am_wz = aero_rows(dur_dwz, dwr_dwz)
    # Static and tether loads w.r.t. theta
    gx_th, gz_th = -wg * c, -wg * s
    bx_th, bz_th = bg * c, bg * s
    tx_th, tz_th = -tz, tx  # d/dth of the ground->body rotation
    fx_th = ax_th + gx_th + bx_th + tx_th
    fz_th = az_th + gz_th + bz_th + tz_th
    m_th = am_th + (gzr * gx_th - gxr * gz_th) + (bzr * bx_th - bxr * bz_th) + (rtz * tx_th - rtx * tz_th)
    mx, mz, iy = m.mass_x, m.mass_z, m.inertia

    js = np.zeros((6, 6))
    dxg_th, dzg_th = s * u - c * w, c * u + s * w
    js[0, 2], js[0, 3], js[0, 4] = dxg_th, -c, -s
    js[1, 2], js[1, 3], js[1, 4] = dzg_th, s, -c
    js[2, 5] = 1.0
    js[3, 2], js[3, 3], js[3, 4], js[3, 5] = fx_th / mx, ax_u / mx, (ax_w - mz * q) / mx, -mz * w / mx
    js[4, 2], js[4, 3], js[4, 4], js[4, 5] = fz_th / mz, (az_u + mx * q) / mz, az_w / mz, mx * u / mz
    js[5, 2] = m_th / iy
    js[5, 3] = (am_u - (mx - mz) * w) / iy
    js[5, 4] = (am_w - (mx - mz) * u) / iy

    jf = np.zeros((6, 2))
    # body tether force: tx = -c FX + s FZ, tz = -s FX - c FZ
    jf[3] = (-c / mx, s / mx)
    jf[4] = (-s / mz, -c / mz)
    jf[5] = ((rtz * -c - rtx * -s) / iy, (rtz * s - rtx * -c) / iy)

    jw = np.zeros((6, 2))
    jw[3] = (ax_wx / mx, ax_wz / mx)
    jw[4] = (az_wx / mz, az_wz / mz)
    jw[5] = (am_wx / iy, am_wz / iy)
    return HullJacobian(js, jf, jw)


def confluence_point(state: ArrayLike, model: HullModel) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Position (m) and velocity (m/s) of the confluence point CT in the ground frame (Eq. 22).

    ``position = r_CM + R(theta) r``, ``velocity = v_CM + q x r`` with ``r`` the CM-to-CT lever arm
    (the note prints ``r_CG``; the rigid-body kinematics need the mass centre, the origin of the
    state). In body axes ``q x r = (q r_z, -q r_x)``. Arrays broadcast on axis 0 like the state.
    The cable's top boundary condition projects this velocity on the top node's tangent/normal.
    """
    st = np.asarray(state, dtype=float)
    c, s = np.cos(st[2]), np.sin(st[2])
    rx, rz = model.r_ct
    ox, oz = _rotate(c, s, rx, rz, False)
    vx, vz = _rotate(c, s, st[3] + st[5] * rz, st[4] - st[5] * rx, False)
    return np.array([st[0] + ox, st[1] + oz]), np.array([vx, vz])


def confluence_point_jacobian(
    state: ArrayLike, model: HullModel
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(d position / d state, d velocity / d state)`` of :func:`confluence_point`, each (2, 6)."""
    _, _, th, u, w, q = _floats(np.asarray(state, dtype=float))
    c, s = math.cos(th), math.sin(th)
    rx, rz = model.r_ct
    ox, oz = _rotate(c, s, rx, rz, False)
    vbx, vbz = u + q * rz, w - q * rx
    vx, vz = _rotate(c, s, vbx, vbz, False)
    jp = np.array([[1.0, 0.0, oz, 0.0, 0.0, 0.0], [0.0, 1.0, -ox, 0.0, 0.0, 0.0]])
    jv = np.array([[0.0, 0.0, vz, -c, -s, oz], [0.0, 0.0, -vx, s, -c, -ox]])
    return jp, jv


# ---------------------------------------------------------------------------------------------
# Trim of the hull alone
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HullTrim:
    """The hull at rest in a steady horizontal wind, and the tether force that holds it.

    Angles in rad. ``tether_force`` is the force of the tether on the hull, ground frame, N:
    ``-tension (cos phi_top, sin phi_top)``; ``phi_top`` is the tether's top tangent angle from
    +X towards +Z (pi/2: vertical). ``confluence_offset``: ground vector CT - CM (m), so the mass
    centre sits at ``top_node - confluence_offset``. ``moment_slope``: dM_CT/dtheta (N m/rad) of the
    moment about the confluence point; negative means statically stable in pitch. ``alpha`` is 0
    when there is no airspeed (it is undefined there and nothing depends on it).
    """

    wind_speed: float
    density: float
    theta: float
    alpha: float
    tension: float
    phi_top: float
    tether_force: NDArray[np.float64]
    confluence_offset: NDArray[np.float64]
    moment_slope: float
    success: bool
    message: str
    moment: float = 0.0  #: N m, residual moment about CT (zero at a trim; see :func:`pitch_balance`)

    @property
    def state(self) -> NDArray[np.float64]:
        """The 6 hull states at trim with the mass centre at the origin (hull at rest)."""
        return np.array([0.0, 0.0, self.theta, 0.0, 0.0, 0.0])


def _moment_about_ct(model: HullModel, theta: Any, wind_speed: float, rho: float, xp: type) -> Any:
    """Moment about the confluence point (N m, nose-up +) of aero, weight and buoyancy, hull at rest.

    Eq. 23 done right: M_CT = M_CM - r_CT x F (the tether itself has no moment about CT).
    """
    _, _, _, _, fx, fz, mom = _loads(model, theta, 0.0, 0.0, wind_speed, 0.0, rho, xp)
    rtx, rtz = model.r_ct
    return mom - (rtz * fx - rtx * fz)


def zero_wind_pitch(model: HullModel) -> float:
    """The statically stable calm-air pitch (rad), in closed form.

    Without wind the moment about CT is ``P sin(theta) + Q cos(theta)`` (weight and buoyancy only),
    zero at ``theta + atan2(Q, P) = 0`` or ``pi``; the stable root has a negative slope. Returns
    the root wrapped to (-pi, pi].
    """
    rtx, rtz = model.r_ct
    wg, bg = model.weight * model.gravity, model.buoyancy * model.gravity
    gxr, gzr = model.r_cg[0] - rtx, model.r_cg[1] - rtz
    bxr, bzr = model.r_cb[0] - rtx, model.r_cb[1] - rtz
    # gravity body (-wg s, wg c), buoyancy (bg s, -bg c): r_z F_x - r_x F_z
    p = -gzr * wg + bzr * bg  # coefficient of sin
    qq = -gxr * wg + bxr * bg  # coefficient of cos
    theta = math.pi - math.atan2(qq, p)
    return math.atan2(math.sin(theta), math.cos(theta))


def trim(
    model: HullModel, wind_speed: float, rho: float, *, limit_deg: float = 80.0, step_deg: float = 0.25
) -> HullTrim:
    """Trim the hull alone in a steady horizontal wind ``wind_speed`` (m/s, along +X) at density ``rho``.

    The moment about the confluence point of aero, weight and buoyancy must vanish; that fixes
    ``theta`` (= ``alpha`` for a hull at rest in a horizontal wind). Of its roots we take the one the
    hull settles into when released level: from ``theta = 0`` follow the sign of the moment to the
    first statically stable root (a grid of ``step_deg`` up to ``limit_deg``, then Brent). The force
    balance then gives the tether force: minus the sum of aero, weight and buoyancy. ``U = 0``
    gives ``T = (B - W) g`` and ``phi_top = pi/2`` exactly.
    """
    u = float(wind_speed)
    rho = float(rho)
    if not u >= 0.0:
        raise ValueError(f"wind_speed = {u!r}: the mean wind blows along +X (downwind), so it must be >= 0")

    def f(t: float) -> float:
        return _moment_about_ct(model, t, u, rho, _Scalar)

    n = math.ceil(limit_deg / step_deg)
    grid = np.radians(step_deg) * np.arange(n + 1)
    f0 = f(0.0)
    theta: float | None = None
    if f0 == 0.0:
        theta = 0.0
    else:
        sign = 1.0 if f0 > 0.0 else -1.0  # the direction the moment turns a level hull
        values = _moment_about_ct(model, sign * grid, u, rho, _Array)
        crossed = np.nonzero(sign * values <= 0.0)[0]
        if crossed.size:
            k = int(crossed[0])
            lo, hi = sorted((sign * grid[k - 1], sign * grid[k]))
            theta = float(brentq(f, lo, hi, xtol=1e-14, rtol=1e-13, maxiter=200))
    if theta is None:
        return HullTrim(
            u, rho, math.nan, math.nan, math.nan, math.nan, np.full(2, math.nan), np.full(2, math.nan), math.nan,
            False, f"no stable pitch trim within +-{limit_deg:g} deg of level (moment about CT keeps one sign)",
        )
    return dataclasses_replace(pitch_balance(model, theta, u, rho), message="trimmed")


def pitch_balance(model: HullModel, theta: float, wind_speed: float, rho: float) -> HullTrim:
    """The tether force that holds the hull at rest at a GIVEN pitch ``theta`` (rad): force balance only.

    Same conventions as :func:`trim`, whose result it is when ``theta`` is the trim pitch; at any
    other pitch the moment about the confluence point (``moment``, N m) is not zero. Used to ask
    which pitch a published tension implies.
    """
    u, rho, theta = float(wind_speed), float(rho), float(theta)
    c, s, aa, nn, _, _, _ = _loads(model, theta, 0.0, 0.0, u, 0.0, rho, _Scalar)
    # Aero in ground axes; weight and buoyancy are vertical whatever the pitch, so add them in the
    # ground frame directly (exact zero-wind answer: no rotation round-off).
    gx, gz = _rotate(c, s, aa, nn, False)
    sum_x, sum_z = gx, gz + model.net_lift
    tension = math.hypot(sum_x, sum_z)
    phi = math.atan2(sum_z, sum_x)
    h = 1e-6
    slope = (_moment_about_ct(model, theta + h, u, rho, _Scalar) - _moment_about_ct(model, theta - h, u, rho, _Scalar))
    alpha = float(air_data([0.0, 0.0, theta, 0.0, 0.0, 0.0], [u, 0.0])[0])
    offset = np.array(_rotate(c, s, *model.r_ct, False))
    moment = _moment_about_ct(model, theta, u, rho, _Scalar)
    return HullTrim(
        u, rho, theta, alpha, tension, phi, np.array([-sum_x, -sum_z]), offset, slope / (2 * h), True,
        "force balance at the given pitch", moment,
    )


# ---------------------------------------------------------------------------------------------
# Calibration against the note's mean tether reactions (reference.md, Table 3)
# ---------------------------------------------------------------------------------------------

NOTE_WINDS: tuple[float, ...] = (12.5, 17.5, 22.5, 27.5, 32.5)
#: Mean tether reaction at the hull (N), Table 3: (sigma_w = 0.9 row, sigma_w = 2.5 row) per mean wind.
NOTE_MEAN_REACTIONS: dict[float, tuple[float, float]] = {
    12.5: (4591.7, 4520.6),
    17.5: (5065.6, 4993.7),
    22.5: (5733.3, 5409.3),
    27.5: (6760.5, 6433.0),
    32.5: (7989.3, 7783.8),
}


def published_mean_reaction(wind_speed: float) -> float:
    """The note's mean tether reaction (N) at ``wind_speed``: the average of its 0.9 and 2.5 m/s rows."""
    a, b = NOTE_MEAN_REACTIONS[wind_speed]
    return 0.5 * (a + b)


def _tether_rise(
    tether: TetherParams,
    density: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    gravity: float,
    tension: float,
    phi_top: float,
    wind_speed: float,
    heights: NDArray[np.float64],
) -> tuple[NDArray[np.float64], float]:
    """Quick static tether from the top down (weight and mean-wind drag; RK4 in s), for the study.

    A rough stand-in for statics.py, good enough to place the hull in the density field:
    ``dT/ds = w sin(phi) - D_t``, ``T dphi/ds = w cos(phi) + D_n`` with the drags of model.md section 1
    at the local density (taken at ``heights``, the node heights of the previous pass). Returns the
    node heights relative to the anchor (top node last) and the tangent angle at the anchor (rad).
    """
    n = heights.size - 1
    ds = tether.length / n
    ea = tether.elastic_modulus * math.pi * tether.diameter**2 / 4.0
    wc = tether.mass_per_length * gravity
    d = tether.diameter
    ref_t = math.pi * d if tether.drag_tangential_reference == "perimeter" else d
    ref_n = d if tether.drag_normal_reference == "diameter" else math.pi * d
    rho_nodes = density(heights)
    kt = 0.5 * ref_t * tether.drag_tangential * wind_speed**2
    kn = 0.5 * ref_n * tether.drag_normal * wind_speed**2

    def rhs(t: float, p: float, rho: float) -> tuple[float, float, float]:
        t = max(t, 1e-6 * ea)
        e = t / ea
        cp, sp = math.cos(p), math.sin(p)
        dt = wc * sp - rho * kt * cp * abs(cp) * (1.0 + e)
        dp = (wc * cp + rho * kn * sp * abs(sp) * (1.0 + e)) / t
        return dt, dp, (1.0 + e) * sp

    drop = np.zeros(n + 1)  # height of each node below the top node
    t, p = tension, phi_top
    for k in range(n, 0, -1):  # integrate downwards: ds < 0
        r1, r0 = float(rho_nodes[k]), float(rho_nodes[k - 1])
        rm = 0.5 * (r1 + r0)
        a = rhs(t, p, r1)
        b = rhs(t - 0.5 * ds * a[0], p - 0.5 * ds * a[1], rm)
        cc = rhs(t - 0.5 * ds * b[0], p - 0.5 * ds * b[1], rm)
        e = rhs(t - ds * cc[0], p - ds * cc[1], r0)
        t -= ds * (a[0] + 2 * b[0] + 2 * cc[0] + e[0]) / 6.0
        p -= ds * (a[1] + 2 * b[1] + 2 * cc[1] + e[1]) / 6.0
        drop[k - 1] = drop[k] + ds * (a[2] + 2 * b[2] + 2 * cc[2] + e[2]) / 6.0
    rise = drop[0]
    return rise - drop, p


@dataclass(frozen=True)
class CalibrationRow:
    """One mean wind of the calibration study (angles in deg, forces in N, heights in m)."""

    wind_speed: float
    height: float  #: mass-centre height above the anchor (quick tether statics)
    density: float
    theta_deg: float
    tension: float
    phi_top_deg: float
    anchor_angle_deg: float  #: tether angle at the anchor (negative: it dips below the anchor)
    published: float
    residual: float  #: tension / published - 1
    alpha_held: bool = False  #: the trim lies outside the trusted alpha range (coefficients held)

    @property
    def residual_percent(self) -> float:
        return 100.0 * self.residual


def trim_at_altitude(
    params: Params,
    wind_speed: float,
    *,
    theta: float | None = None,
    nodes: int = 60,
    tolerance: float = 0.05,
    max_iterations: int = 60,
) -> tuple[HullTrim, float, float]:
    """Trim with the density at an estimated hull height (a fixed point of trim and quick tether statics).

    Returns ``(trim, height of the mass centre above the anchor (m), tether angle at the anchor (rad))``.
    Uniform mean wind; the density follows ``params.atmosphere``. With ``theta`` (rad) the hull is
    held at that pitch (:func:`pitch_balance`) instead of trimmed. A study tool: the lead's coupled
    trim (statics.py) supersedes it.
    """
    model = HullModel.from_params(params)

    def density(h: NDArray[np.float64]) -> NDArray[np.float64]:
        return air_density(params.atmosphere, h)

    def solve(rho: float) -> HullTrim:
        return trim(model, wind_speed, rho) if theta is None else pitch_balance(model, theta, wind_speed, rho)

    heights = np.linspace(0.0, 0.97 * params.tether.length, nodes + 1)
    height_cm = heights[-1]
    result = solve(float(density(np.array(height_cm))))
    anchor_angle = math.nan
    for _ in range(max_iterations):
        if not result.success:
            break
        heights, anchor_angle = _tether_rise(
            params.tether, density, params.environment.gravity, result.tension, result.phi_top, wind_speed, heights
        )
        new_height = heights[-1] - result.confluence_offset[1]
        result = solve(float(density(np.array(new_height))))
        if abs(new_height - height_cm) < tolerance:
            height_cm = new_height
            break
        height_cm = new_height
    return result, float(height_cm), anchor_angle


def calibration_study(params: Params, winds: Sequence[float] = NOTE_WINDS) -> list[CalibrationRow]:
    """Trimmed top tension against the note's mean reactions, one row per mean wind."""
    rows = []
    lo, hi = params.aero.alpha_min, params.aero.alpha_max
    for u in winds:
        tr, h, anchor = trim_at_altitude(params, u)
        pub = published_mean_reaction(u)
        alpha = math.degrees(tr.alpha)  # NaN (failed trim) compares False: not flagged as held
        rows.append(
            CalibrationRow(
                u, h, tr.density, math.degrees(tr.theta), tr.tension, math.degrees(tr.phi_top),
                math.degrees(anchor), pub, tr.tension / pub - 1.0, alpha < lo or alpha > hi,
            )
        )
    return rows


def implied_pitch_windows(
    params: Params,
    winds: Sequence[float] = NOTE_WINDS,
    *,
    tolerance: float = 0.05,
    pitch_deg: Sequence[float] | None = None,
) -> list[tuple[float, float, float, float]]:
    """Which pitch reproduces each published mean: ``(U, lowest, highest, best)`` in deg, per wind.

    The hull is held at each pitch of ``pitch_deg`` (ascending; default -3 to 3 deg in steps of
    0.05; force balance, density at the quick-statics height); the window is the highest contiguous band of pitch where
    ``|T/T_pub - 1| < tolerance`` (a second band at negative pitch, where down-force presses the hull
    towards the ground, is left out), ``best`` the pitch of least miss in it. Independent of the
    geometry except through the small CT offset used for the height: what ANY geometry must trim at.
    """
    if pitch_deg is None:
        pitch_deg = [round(0.05 * k, 2) for k in range(-60, 61)]
    out = []
    for u in winds:
        pub = published_mean_reaction(u)
        miss = np.array([trim_at_altitude(params, u, theta=math.radians(a))[0].tension / pub - 1.0 for a in pitch_deg])
        ok = np.abs(miss) < tolerance
        if not ok.any():
            out.append((u, math.nan, math.nan, math.nan))
            continue
        hi = int(np.nonzero(ok)[0][-1])
        lo = hi
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        best = lo + int(np.argmin(np.abs(miss[lo : hi + 1])))
        out.append((u, pitch_deg[lo], pitch_deg[hi], pitch_deg[best]))
    return out


@dataclass(frozen=True)
class GeometryStudy:
    """A hull geometry (the ``hull.*`` keys that differ from the base) and its calibration rows."""

    label: str
    overrides: Mapping[str, float]
    zero_wind_pitch_deg: float
    rows: list[CalibrationRow] = field(default_factory=list)

    @property
    def max_abs_residual(self) -> float:
        return max(abs(r.residual) for r in self.rows)


def study_geometry(params: Params, label: str, overrides: Mapping[str, float] | None = None) -> GeometryStudy:
    """Calibration rows of ``params`` with ``hull.*`` overrides; the mass centre follows CG and CB.

    Overrides name the keys without the section (``{'ct_below': 7.0}``). If they move the CG or CB
    and do not give ``cm_aft``/``cm_below``, the mass centre is recomputed with :func:`mass_centre`.
    """
    overrides = dict(overrides or {})
    p = with_overrides(params, {f"hull.{k}": v for k, v in overrides.items()})
    moves_mass = any(k.startswith(("cg_", "cb_")) or k in ("weight", "mass") for k in overrides)
    if moves_mass and "cm_aft" not in overrides and "cm_below" not in overrides:
        cm_aft, cm_below = mass_centre(p.hull)
        p = with_overrides(p, {"hull.cm_aft": cm_aft, "hull.cm_below": cm_below})
    model = HullModel.from_params(p)
    return GeometryStudy(label, overrides, math.degrees(zero_wind_pitch(model)), calibration_study(p))


#: The plausible box of docs/hull_derivation.md section 10 (m from the nose; L = 32.8 m, R = 5.45 m).
PLAUSIBLE_BOX: dict[str, tuple[float, ...]] = {
    "cb_aft": (13.78, 14.10, 14.43, 14.76),  # 0.42, 0.43, 0.44, 0.45 L: volume centroid
    "cg_offset_aft": (-1.5, -0.75, 0.0, 0.75, 1.5),  # CG axially within +-1.5 m of the CB
    "cg_below": (0.5, 1.0, 1.5, 2.0),  # slightly below the CB (on the axis)
    "ct_offset_forward": tuple(0.25 * k for k in range(17)),  # CT 0-4 m forward of the CB
    "ct_below": (6.0, 7.0, 8.0, 9.0, 10.0, 11.0),  # 0.55-5.55 m below the envelope bottom
}


def plausible_geometry_search(
    params: Params,
    *,
    box: Mapping[str, Sequence[float]] = PLAUSIBLE_BOX,
    max_zero_wind_pitch_deg: float = 3.0,
    heights: Mapping[float, float] | None = None,
    keep: int = 10,
) -> list[tuple[float, dict[str, float], float]]:
    """Grid search of the plausible box for the smallest max |residual| against the note's means.

    Fast screening: the density is fixed per wind at ``heights`` (m above the anchor; default: the
    heights the plausible geometries fly at, about 880-780 m); re-check the winner with
    :func:`study_geometry`. Geometries whose calm-air pitch exceeds ``max_zero_wind_pitch_deg``
    (or that have no stable calm-air trim) are rejected. Returns the best ``keep`` as
    ``(max |residual|, hull overrides, zero-wind pitch in deg)``.
    """
    heights = dict(heights or {12.5: 880.0, 17.5: 830.0, 22.5: 805.0, 27.5: 790.0, 32.5: 780.0})
    rho = {u: float(air_density(params.atmosphere, np.array(h))) for u, h in heights.items()}
    found = []
    for cb in box["cb_aft"]:
        for dg in box["cg_offset_aft"]:
            for bg in box["cg_below"]:
                for dt in box["ct_offset_forward"]:
                    for bt in box["ct_below"]:
                        geo = {"cb_aft": cb, "cb_below": 0.0, "cg_aft": cb + dg, "cg_below": bg, "ct_aft": cb - dt,
                               "ct_below": bt}
                        hp = dataclasses_replace(params.hull, **geo)
                        cm_aft, cm_below = mass_centre(hp)
                        hp = dataclasses_replace(hp, cm_aft=cm_aft, cm_below=cm_below)
                        model = HullModel.from_sections(hp, params.aero, params.environment.gravity)
                        pitch = math.degrees(zero_wind_pitch(model))
                        if abs(pitch) > max_zero_wind_pitch_deg:
                            continue
                        worst = 0.0
                        for u, r in rho.items():
                            tr = trim(model, u, r)
                            miss = abs(tr.tension / published_mean_reaction(u) - 1.0) if tr.success else math.inf
                            worst = max(worst, miss)
                        found.append((worst, {k: round(v, 4) for k, v in geo.items()}, pitch))
    found.sort(key=lambda item: item[0])
    return found[:keep]


def format_study(study: GeometryStudy) -> str:
    """A Markdown table of one geometry's calibration rows."""
    head = (
        f"**{study.label}** — zero-wind pitch {study.zero_wind_pitch_deg:+.2f} deg, "
        f"max |residual| {100 * study.max_abs_residual:.1f} %\n\n"
        "| U (m/s) | h_CM (m) | rho (kg/m^3) | theta = alpha (deg) | phi_top (deg) | phi_anchor (deg) "
        "| T_top (N) | published (N) | residual (%) |\n|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r.wind_speed:g} | {r.height:.0f} | {r.density:.4f} | {r.theta_deg:.2f}{'*' if r.alpha_held else ''} "
        f"| {r.phi_top_deg:.1f} "
        f"| {r.anchor_angle_deg:.1f} | {r.tension:.0f} | {r.published:.0f} | {r.residual_percent:+.1f} |"
        for r in study.rows
    ]
    return head + "\n".join(lines) + "\n"


def confluence_sweep(
    params: Params, ct_forward_of_cb: Sequence[float], ct_below: Sequence[float]
) -> list[GeometryStudy]:
    """Calibration rows as the confluence point moves (the other positions as in ``params``).

    ``ct_forward_of_cb``: m forward of the CB; ``ct_below``: m below the axis (negative: above).
    """
    return [
        study_geometry(params, f"CT {f:g} m fwd of CB, {b:g} m below axis", {"ct_aft": params.hull.cb_aft - f,
                                                                           "ct_below": b})
        for f in ct_forward_of_cb
        for b in ct_below
    ]


def format_sweep(studies: Sequence[GeometryStudy]) -> str:
    """A compact Markdown table of a :func:`confluence_sweep`: trim angle and residual per wind."""
    winds = [r.wind_speed for r in studies[0].rows]
    head = (
        "| ct_aft (m) | ct_below (m) | calm-air pitch (deg) | "
        + " | ".join(f"theta @{u:g}" for u in winds)
        + " | "
        + " | ".join(f"T/T_pub-1 @{u:g} (%)" for u in winds)
        + " |\n|"
        + "---|" * (3 + 2 * len(winds))
        + "\n"
    )
    lines = []
    for st in studies:
        pitch = st.zero_wind_pitch_deg
        pitch_text = f"{pitch:+.1f}" if abs(pitch) < 90.0 else f"{pitch:+.0f} (capsizes)"
        lines.append(
            f"| {st.overrides['ct_aft']:.2f} | {st.overrides['ct_below']:.2f} | {pitch_text} | "
            + " | ".join(
                (f"{r.theta_deg:.2f}" + ("*" if r.alpha_held else "")) if math.isfinite(r.theta_deg) else "no trim"
                for r in st.rows
            )
            + " | "
            + " | ".join(f"{r.residual_percent:+.0f}" if math.isfinite(r.residual) else "-" for r in st.rows)
            + " |"
        )
    note = "\n\\* trim outside the trusted alpha range: coefficients held at their end values\n"
    return head + "\n".join(lines) + "\n" + (note if any(r.alpha_held for st in studies for r in st.rows) else "")


#: The confluence-point positions of the sweep in docs/hull_derivation.md (m forward of the CB; m below the axis).
SWEEP_FORWARD: tuple[float, ...] = (0.0, 2.0, 3.75)
SWEEP_BELOW: tuple[float, ...] = (11.0, 8.0, 6.0, 3.0, 0.0, -3.0, -5.6)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the calibration study of docs/hull_derivation.md.

    ``python -m tether_sim.hull [--search] [--windows] [--sweep] [preset.yaml ...]``: the shipped
    default, then each preset; ``--search`` adds the plausible-box search, ``--windows`` the pitch
    each published mean implies, ``--sweep`` the confluence-point sweep.
    """
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    base = load_params()
    if "--search" in args:
        print("Plausible-box search (fixed density per wind), best first:\n")
        for worst, geo, pitch in plausible_geometry_search(base, keep=5):
            print(f"  max |residual| {100 * worst:6.1f} %  calm-air pitch {pitch:+.2f} deg  {geo}")
        print()
    if "--windows" in args:
        print("Pitch that reproduces each published mean within 5 % (hull held at that pitch):\n")
        print("| U (m/s) | lowest (deg) | highest (deg) | best (deg) |\n|---|---|---|---|")
        for u, lo, hi, best in implied_pitch_windows(base):
            print(f"| {u:g} | {lo:.2f} | {hi:.2f} | {best:.2f} |")
        print()
    if "--sweep" in args:
        print("Confluence-point sweep (CG, CB as shipped):\n")
        print(format_sweep(confluence_sweep(base, SWEEP_FORWARD, SWEEP_BELOW)))
    print(format_study(study_geometry(base, "shipped default (config/kari_32m.yaml)", {})))
    for path in (a for a in args if not a.startswith("--")):
        print(format_study(study_geometry(load_params(path), f"preset {path}", {})))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
