"""The hull (aerostat) as a longitudinal rigid body: aerodynamics, equations of motion, trim.

ROS-free and pure: every function takes the hull state and its inputs and returns numbers; the
coupled step (system.py) owns time. The derivation, the axes and every sign are written out in
``docs/hull_derivation.md``; the names below follow it. The calibration of the geometry against
the note's mean tether reactions is :mod:`tether_sim.calibration` (it uses the coupled trim).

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
from dataclasses import dataclass
from dataclasses import replace as dataclasses_replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from .params import AeroParams, HullParams, ParameterError, Params

__all__ = [
    "HullJacobian",
    "HullModel",
    "HullTrim",
    "aero_coefficients",
    "air_data",
    "body_to_ground",
    "confluence_point",
    "confluence_point_jacobian",
    "hull_derivative",
    "hull_jacobian",
    "mass_centre",
    "pitch_balance",
    "trim",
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
    """The hull at rest in a steady wind (horizontal, or tilted by a vertical wind), and the tether's force on it.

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


def _moment_about_ct(
    model: HullModel, theta: Any, wind_speed: float, rho: float, xp: type, vertical_wind: float = 0.0
) -> Any:
    """Moment about the confluence point (N m, nose-up +) of aero, weight and buoyancy, hull at rest.

    Eq. 23 done right: M_CT = M_CM - r_CT x F (the tether itself has no moment about CT).
    """
    _, _, _, _, fx, fz, mom = _loads(model, theta, 0.0, 0.0, wind_speed, vertical_wind, rho, xp)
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
    model: HullModel,
    wind_speed: float,
    rho: float,
    *,
    limit_deg: float = 80.0,
    step_deg: float = 0.25,
    vertical_wind: float = 0.0,
) -> HullTrim:
    """Trim the hull alone in a steady horizontal wind ``wind_speed`` (m/s, along +X) at density ``rho``.

    ``vertical_wind`` (m/s, + up; default 0) tilts the steady wind: the hull's quasi-static re-trim in
    a slow vertical gust (at fixed density, with the gust on the hull only, the zero-frequency limit of
    :mod:`tether_sim.linear`'s transfer function; test_linear.py).

    The moment about the confluence point of aero, weight and buoyancy must vanish; that fixes
    ``theta`` (= ``alpha`` for a hull at rest in a horizontal wind). Of its roots we take the one the
    hull settles into when released level: from ``theta = 0`` follow the sign of the moment to the
    first statically stable root (a grid of ``step_deg`` up to ``limit_deg``, then Brent). The force
    balance then gives the tether force: minus the sum of aero, weight and buoyancy. ``U = 0``
    gives ``T = (B - W) g`` and ``phi_top = pi/2`` exactly.
    """
    u = float(wind_speed)
    rho = float(rho)
    vertical = float(vertical_wind)
    if not u >= 0.0:
        raise ValueError(f"wind_speed = {u!r}: the mean wind blows along +X (downwind), so it must be >= 0")
    if not math.isfinite(vertical):
        raise ValueError(f"vertical_wind = {vertical!r}: expected a finite speed (m/s)")

    def f(t: float) -> float:
        return _moment_about_ct(model, t, u, rho, _Scalar, vertical)

    n = math.ceil(limit_deg / step_deg)
    grid = np.radians(step_deg) * np.arange(n + 1)
    f0 = f(0.0)
    theta: float | None = None
    if f0 == 0.0:
        theta = 0.0
    else:
        sign = 1.0 if f0 > 0.0 else -1.0  # the direction the moment turns a level hull
        values = _moment_about_ct(model, sign * grid, u, rho, _Array, vertical)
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
    return dataclasses_replace(pitch_balance(model, theta, u, rho, vertical), message="trimmed")


def pitch_balance(
    model: HullModel, theta: float, wind_speed: float, rho: float, vertical_wind: float = 0.0
) -> HullTrim:
    """The tether force that holds the hull at rest at a GIVEN pitch ``theta`` (rad): force balance only.

    Same conventions as :func:`trim` (``vertical_wind``, m/s + up, tilts the wind), whose result it is
    when ``theta`` is the trim pitch; at any other pitch the moment about the confluence point
    (``moment``, N m) is not zero. Used to ask which pitch a published tension implies.
    """
    u, rho, theta, vertical = float(wind_speed), float(rho), float(theta), float(vertical_wind)
    if not math.isfinite(vertical):
        raise ValueError(f"vertical_wind = {vertical!r}: expected a finite speed (m/s)")
    c, s, aa, nn, _, _, _ = _loads(model, theta, 0.0, 0.0, u, vertical, rho, _Scalar)
    # Aero in ground axes; weight and buoyancy are vertical whatever the pitch, so add them in the
    # ground frame directly (exact zero-wind answer: no rotation round-off).
    gx, gz = _rotate(c, s, aa, nn, False)
    sum_x, sum_z = gx, gz + model.net_lift
    tension = math.hypot(sum_x, sum_z)
    phi = math.atan2(sum_z, sum_x)
    h = 1e-6
    slope = _moment_about_ct(model, theta + h, u, rho, _Scalar, vertical) - _moment_about_ct(
        model, theta - h, u, rho, _Scalar, vertical
    )
    alpha = float(air_data([0.0, 0.0, theta, 0.0, 0.0, 0.0], [u, vertical])[0])
    offset = np.array(_rotate(c, s, *model.r_ct, False))
    moment = _moment_about_ct(model, theta, u, rho, _Scalar, vertical)
    return HullTrim(
        u, rho, theta, alpha, tension, phi, np.array([-sum_x, -sum_z]), offset, slope / (2 * h), True,
        "force balance at the given pitch", moment,
    )
