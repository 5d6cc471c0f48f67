"""The hull (aerostat) as a longitudinal rigid body: aerodynamics, equations of motion, trim.

ROS-free and pure: every function takes the hull state and its inputs and returns numbers; the
coupled step (system.py) owns time. The derivation, the axes and every sign are written out in
``docs/hull_derivation.md``; the names below follow it. The calibration of the geometry against
the note's mean tether reactions is ``tools/calibration.py`` (it uses the coupled trim).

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

from .jit import compiled
from .params import AeroParams, HullParams, ParameterError, Params
from .roots import brentq

__all__ = [
    "HullJacobian",
    "HullModel",
    "HullTrim",
    "aero_coefficients",
    "air_data",
    "body_to_ground",
    "confluence_point",
    "confluence_point_jacobian",
    "fin_factor",
    "hull_derivative",
    "hull_jacobian",
    "mass_centre",
    "pitch_balance",
    "trim",
    "zero_wind_pitch",
]

_DEG = 180.0 / math.pi

# Indices of HullModel.constants(), the hull as compiled code sees it.
(H_GRAVITY, H_WEIGHT, H_BUOYANCY, H_MASS_X, H_MASS_Z, H_INERTIA, H_AREA, H_LENGTH, H_NOSE_X, H_NOSE_Z, H_CG_X,
 H_CG_Z, H_CB_X, H_CB_Z, H_CT_X, H_CT_Z, H_CN0, H_CN1, H_CA0, H_CA1, H_CA2, H_CM0, H_CM1, H_ALPHA_MIN,
 H_ALPHA_MAX, H_FIN_K, H_FIN_X, H_ENVELOPE_X, H_ENVELOPE_Z, H_SEMI_LENGTH, H_RADIUS) = range(31)
HULL_CONSTANTS = 31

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
    #: m^2/rad, the fins' pitch-rate normal-force factor ``K_f = (S_f / 2) a_f eta_f``
    #: (``aero.rate_terms: fins``; 0 with ``none``): docs/hull_derivation.md section 4a
    fin_factor: float = 0.0
    #: m, body x of the fins' aerodynamic centre from the CM (negative: aft of it)
    fin_x: float = 0.0
    #: m, the envelope's centre from the CM (body axes): the extent of the hull for its ground clearance
    #: (:func:`hull_lowest_point_at`) is the prolate spheroid of the hull's length and maximum diameter
    r_envelope: tuple[float, float] = (0.0, 0.0)
    semi_length: float = 0.0  #: m, half the hull length: the spheroid's semi-axis along the hull axis
    radius: float = 0.0  #: m, half the maximum diameter: the spheroid's equatorial radius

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
            fin_factor=fin_factor(aero),
            fin_x=-(aero.fin_aft - hull.cm_aft),
            r_envelope=vec(0.5 * hull.length, 0.0),
            semi_length=0.5 * hull.length,
            radius=0.5 * hull.diameter,
        )

    @classmethod
    def from_params(cls, params: Params) -> HullModel:
        """Build from the whole parameter tree."""
        return cls.from_sections(params.hull, params.aero, params.environment.gravity)

    def constants(self) -> NDArray[np.float64]:
        """The model as one float array for compiled code (indices ``H_*`` of this module), built once."""
        cached = self.__dict__.get("_constants")
        if cached is None:
            cached = np.array([
                self.gravity, self.weight, self.buoyancy, self.mass_x, self.mass_z, self.inertia, self.area,
                self.length, *self.r_nose, *self.r_cg, *self.r_cb, *self.r_ct, *self.cn, *self.ca, *self.cm,
                self.alpha_min, self.alpha_max, self.fin_factor, self.fin_x, *self.r_envelope, self.semi_length,
                self.radius,
            ], dtype=float)
            object.__setattr__(self, "_constants", cached)
        return cached

    @property
    def net_lift(self) -> float:
        """(B - W) g in newtons: the static lift of the hull alone (the zero-wind top tension)."""
        return (self.buoyancy - self.weight) * self.gravity


def fin_factor(aero: AeroParams) -> float:
    """``K_f = (S_f / 2) a_f eta_f`` (m^2/rad) of ``aero.rate_terms: fins``; 0 for ``none``.

    ``S_f`` (``aero.fin_area``) is all fins together; ``n >= 3`` equally spaced fins (cruciform,
    X or inverted Y) present half of it in pitch: the normal force of a fin at dihedral ``g`` from the
    horizontal projects by ``cos^2 g``, and ``sum cos^2 g_k = n / 2``. ``a_f`` (1/rad) is the lift
    slope of a pair of opposite fins on their own area, ``eta_f`` the hull's interference on it.
    The fins' normal force due to the pitch rate is ``-rho/2 V K_f (q l_f)`` (docs/hull_derivation.md 4a).
    """
    if aero.rate_terms == "none":
        return 0.0
    return 0.5 * aero.fin_area * aero.fin_lift_slope * aero.fin_efficiency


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


@compiled
def rotate(c: float, s: float, a: float, b: float, inverse: bool) -> tuple[float, float]:
    """The one definition of the body <-> ground rotation, from cos/sin of the pitch.

    Body unit vectors in ground components: x_b = (-c, s), z_b = (-s, -c). So a body vector
    (a, b) = a x_b + b z_b has ground components (-c a - s b, s a - c b); the inverse is the
    transpose (projections on x_b and z_b).
    """
    if inverse:
        return -c * a + s * b, -s * a - c * b
    return -c * a - s * b, s * a - c * b


@compiled
def _rotate_points(theta: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64], inverse: bool,
                   out_a: NDArray[np.float64], out_b: NDArray[np.float64]) -> None:
    for j in range(theta.size):
        out_a[j], out_b[j] = rotate(math.cos(theta[j]), math.sin(theta[j]), a[j], b[j], inverse)


@compiled
def relative_air_at(c: float, s: float, u: float, w: float, wx: float, wz: float) -> tuple[
        float, float, float, float, float]:
    """The hull's air data (Eqs. 19-21) from the cos/sin ``c, s`` of its pitch, its body velocity ``(u, w)``
    (m/s, x forward, z down) and the wind ``(wx, wz)`` at it (m/s, ground frame): ``(wu, ww, u_rel, w_rel,
    alpha)``, the wind in body axes, the hull's velocity relative to the air in body axes (m/s) and the angle
    of attack ``alpha = atan2(w_rel, u_rel)`` (rad). The one definition of the angle of attack."""
    wu, ww = rotate(c, s, wx, wz, True)
    ur, wr = u - wu, w - ww
    return wu, ww, ur, wr, math.atan2(wr, ur)


@compiled
def _air_data_points(theta: NDArray[np.float64], u: NDArray[np.float64], w: NDArray[np.float64],
                     wx: NDArray[np.float64], wz: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    for j in range(theta.size):
        _, _, ur, wr, alpha = relative_air_at(math.cos(theta[j]), math.sin(theta[j]), u[j], w[j], wx[j], wz[j])
        out[0, j], out[1, j], out[2, j], out[3, j] = alpha, math.sqrt(ur * ur + wr * wr), ur, wr


def body_to_ground(theta: ArrayLike, a: ArrayLike, b: ArrayLike, *, inverse: bool = False) -> tuple[Any, Any]:
    """Rotate a vector between hull body axes and the ground frame.

    ``inverse=False``: ``(a, b)`` are body components ``(x forward, z down)``; returns ground
    ``(X downwind, Z up)``. ``inverse=True``: ``(a, b)`` are ground ``(X, Z)``; returns body
    ``(x, z)``. ``theta`` is the pitch in rad (nose-up positive); arrays broadcast. Units are
    whatever the vector carries.
    """
    th, aa, bb = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (theta, a, b)))
    flat = [np.ascontiguousarray(v).ravel() for v in (th, aa, bb)]
    out_a, out_b = np.empty(flat[0].size), np.empty(flat[0].size)
    _rotate_points(*flat, bool(inverse), out_a, out_b)
    return out_a.reshape(th.shape), out_b.reshape(th.shape)


# ---------------------------------------------------------------------------------------------
# Aerodynamics
# ---------------------------------------------------------------------------------------------


@compiled
def coefficients_at(h: NDArray[np.float64], alpha_deg: float) -> tuple[float, float, float]:
    """``(C_N, C_A, C_M0)`` at ``alpha_deg`` (deg), held at the ends of the trusted range (Eqs. 13-15)."""
    a = min(max(alpha_deg, h[H_ALPHA_MIN]), h[H_ALPHA_MAX])
    return h[H_CN0] + h[H_CN1] * a, h[H_CA0] + (h[H_CA1] + h[H_CA2] * a) * a, h[H_CM0] + h[H_CM1] * a


@compiled
def _coefficients_points(h: NDArray[np.float64], alpha: NDArray[np.float64], cn: NDArray[np.float64],
                         ca: NDArray[np.float64], cm: NDArray[np.float64]) -> None:
    for j in range(alpha.size):
        cn[j], ca[j], cm[j] = coefficients_at(h, alpha[j])


def aero_coefficients(alpha_deg: ArrayLike, model: HullModel) -> tuple[Any, Any, Any]:
    """``(C_N, C_A, C_M0)`` at angle of attack ``alpha_deg`` (degrees), Eqs. 13-15.

    ``C_N``: normal force along body +z (down; negative is lift). ``C_A``: axial force along body
    +x (negative is drag). ``C_M0``: pitching moment about the nose, positive nose-up, referred to
    ``q0 S C``. Outside ``[alpha_min, alpha_max]`` the end values are held: the fits come from
    small-angle tests and ``C_A`` would otherwise turn into thrust beyond about +19 / -21 deg.
    """
    alpha = np.asarray(alpha_deg, dtype=float)
    flat = np.ascontiguousarray(alpha).ravel()
    out = [np.empty(flat.size) for _ in range(3)]
    _coefficients_points(model.constants(), flat, *out)
    return tuple(c.reshape(alpha.shape) for c in out)


def air_data(state: ArrayLike, wind: ArrayLike) -> tuple[Any, Any, Any, Any]:
    """``(alpha, airspeed, u_rel, w_rel)`` of the hull (Eqs. 19-21).

    ``state``: the 6 hull states (axis 0). ``wind``: air velocity at the hull in the ground frame,
    ``(W_X, W_Z)`` m/s (``W_Z > 0`` is an up-gust). ``u_rel, w_rel`` are the body-axis components
    of the hull's velocity relative to the air; ``alpha = atan2(w_rel, u_rel)`` in rad and the
    airspeed ``U`` in m/s. A hull at rest in a horizontal wind has ``alpha = theta``; an up-gust
    raises ``alpha``. States and winds broadcast (:func:`relative_air_at` at each).
    """
    state = np.asarray(state, dtype=float)
    wind = np.asarray(wind, dtype=float)
    arrays = np.broadcast_arrays(state[2], state[3], state[4], wind[0], wind[1])
    flat = [np.ascontiguousarray(v).ravel() for v in arrays]
    out = np.empty((4, flat[0].size))
    _air_data_points(*flat, out)
    alpha, airspeed, ur, wr = (v.reshape(arrays[0].shape)[()] for v in out)  # [()]: a scalar for one state
    return alpha, airspeed, ur, wr


# ---------------------------------------------------------------------------------------------
# Equations of motion (compiled; the coupled step calls them at every Newton iterate)
# ---------------------------------------------------------------------------------------------


@compiled
def loads_at(h: NDArray[np.float64], th: float, u: float, w: float, q: float, wx: float, wz: float,
             rho: float) -> tuple[float, float, float, float, float, float, float]:
    """Body-axis force ``(X, Z)`` (N) and moment ``M`` about the CM (N m) of aero, weight, buoyancy.

    ``q`` (rad/s) is the pitch rate: with ``aero.rate_terms: fins`` the fins' normal force due to
    their incidence change ``q l_f / V``, in the dimensional form ``N_q = rho/2 V K_f q x_f`` at the
    fins (``x_f`` their body x from the CM, negative aft; smooth at zero airspeed, no division by V),
    and its moment ``-x_f N_q = -rho/2 V K_f x_f^2 q`` (docs/hull_derivation.md section 4a).
    Returns ``(c, s, A, N, X, Z, M)``: ``c, s`` the cos/sin of the pitch (reused by the caller),
    ``A, N`` the aerodynamic axial and normal forces of the static fits alone (at the nose).
    Moments use ``(r x F)_y = r_z F_x - r_x F_z`` (positive nose-up) with ``r`` from the CM.
    """
    c, s = math.cos(th), math.sin(th)
    _, _, ur, wr, alpha = relative_air_at(c, s, u, w, wx, wz)  # hull velocity relative to the air (Eq. 19-20)
    cn, ca, cm = coefficients_at(h, alpha * _DEG)
    airspeed2 = ur * ur + wr * wr
    qs = 0.5 * rho * airspeed2 * h[H_AREA]  # q0 S
    aa, nn, m0 = ca * qs, cn * qs, cm * qs * h[H_LENGTH]  # A, N at the nose; M0 about the nose
    wg, bg = h[H_WEIGHT] * h[H_GRAVITY], h[H_BUOYANCY] * h[H_GRAVITY]
    # gravity (0, -W g) and buoyancy (0, +B g) in ground axes, in body axes:
    gx, gz = -wg * s, wg * c
    bx, bz = bg * s, -bg * c
    # the fins at their local incidence: the pitch rate moves them through the air at -q x_f (body z)
    xf = h[H_FIN_X]
    nq = 0.5 * rho * math.sqrt(airspeed2) * h[H_FIN_K] * q * xf  # along body +z, at the fins
    fx = aa + gx + bx
    fz = nn + nq + gz + bz
    mom = (m0 + (h[H_NOSE_Z] * aa - h[H_NOSE_X] * nn) - xf * nq + (h[H_CG_Z] * gx - h[H_CG_X] * gz)
           + (h[H_CB_Z] * bx - h[H_CB_X] * bz))
    return c, s, aa, nn, fx, fz, mom


@compiled
def derivative_into(h: NDArray[np.float64], X: NDArray[np.float64], wx: float, wz: float, rho: float,
                    fxg: float, fzg: float, out: NDArray[np.float64]) -> None:
    """Time derivative of the 6 hull states into ``out``: :func:`hull_derivative` for one state."""
    th, u, w, q = X[2], X[3], X[4], X[5]
    c, s, _, _, fx, fz, mom = loads_at(h, th, u, w, q, wx, wz, rho)
    tx, tz = rotate(c, s, fxg, fzg, True)  # tether force in body axes
    rtx, rtz = h[H_CT_X], h[H_CT_Z]
    fx = fx + tx
    fz = fz + tz
    mom = mom + rtz * tx - rtx * tz
    mx, mz = h[H_MASS_X], h[H_MASS_Z]
    # Kirchhoff's equations in body axes (rotating frame): d(P)/dt + omega x P = F,
    # dH/dt + v x P = M, with P = (m_x u, m_z w), H = I q. For m_x = m_z they reduce to Newton's.
    out[3] = (fx - mz * q * w) / mx
    out[4] = (fz + mx * q * u) / mz
    out[5] = (mom - (mx - mz) * u * w) / h[H_INERTIA]
    out[0], out[1] = rotate(c, s, u, w, False)  # the mass centre's velocity in the ground frame
    out[2] = q


@compiled
def _derivative_batch(h: NDArray[np.float64], states: NDArray[np.float64], inputs: NDArray[np.float64],
                      out: NDArray[np.float64]) -> None:
    for j in range(states.shape[1]):
        derivative_into(h, states[:, j], inputs[0, j], inputs[1, j], inputs[2, j], inputs[3, j], inputs[4, j],
                        out[:, j])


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
    """
    state = np.asarray(state, dtype=float)
    wind = np.asarray(wind, dtype=float)
    force = np.asarray(tether_force, dtype=float)
    batch = np.broadcast_shapes(state.shape[1:], wind.shape[1:], np.shape(rho), force.shape[1:])
    states = np.ascontiguousarray(np.broadcast_to(state, (6, *batch)).reshape(6, -1))
    inputs = np.stack([np.broadcast_to(v, batch).ravel() for v in (wind[0], wind[1], rho, force[0], force[1])])
    out = np.empty_like(states)
    _derivative_batch(model.constants(), states, np.ascontiguousarray(inputs), out)
    return out.reshape((6, *batch))


class HullJacobian(NamedTuple):
    """Partial derivatives of :func:`hull_derivative` (rows: the 6 derivatives)."""

    state: NDArray[np.float64]  #: (6, 6), w.r.t. (X, Z, theta, u, w, q)
    force: NDArray[np.float64]  #: (6, 2), w.r.t. the tether force (F_X, F_Z) on the hull, ground
    wind: NDArray[np.float64]  #: (6, 2), w.r.t. the wind (W_X, W_Z) at the hull, ground


@compiled
def jacobian_into(h: NDArray[np.float64], X: NDArray[np.float64], wx: float, wz: float, rho: float, fxg: float,
                  fzg: float, js: NDArray[np.float64], jf: NDArray[np.float64], jw: NDArray[np.float64]) -> None:
    """Analytic Jacobian of :func:`derivative_into` into ``js`` (6, 6), ``jf`` (6, 2), ``jw`` (6, 2)."""
    th, u, w, q = X[2], X[3], X[4], X[5]
    c, s = math.cos(th), math.sin(th)
    wu, ww, ur, wr, alpha = relative_air_at(c, s, u, w, wx, wz)
    a_raw = alpha * _DEG
    inside = 1.0 if h[H_ALPHA_MIN] < a_raw < h[H_ALPHA_MAX] else 0.0
    cn, ca, cmo = coefficients_at(h, a_raw)
    a_deg = min(max(a_raw, h[H_ALPHA_MIN]), h[H_ALPHA_MAX])
    # slopes per radian of alpha
    dcn = inside * h[H_CN1] * _DEG
    dca = inside * (h[H_CA1] + 2.0 * h[H_CA2] * a_deg) * _DEG
    dcm = inside * h[H_CM1] * _DEG
    rs = rho * h[H_AREA]
    # d(C qs)/d(ur), d(C qs)/d(wr) with qs = rho S V^2 / 2, dalpha/dur = -wr/V^2, dalpha/dwr = ur/V^2
    half = 0.5 * rs
    da_ur, da_wr = ca * rs * ur - dca * half * wr, ca * rs * wr + dca * half * ur
    dn_ur, dn_wr = cn * rs * ur - dcn * half * wr, cn * rs * wr + dcn * half * ur
    length = h[H_LENGTH]
    dm_ur, dm_wr = length * (cmo * rs * ur - dcm * half * wr), length * (cmo * rs * wr + dcm * half * ur)
    nx, nz = h[H_NOSE_X], h[H_NOSE_Z]
    gxr, gzr = h[H_CG_X], h[H_CG_Z]
    bxr, bzr = h[H_CB_X], h[H_CB_Z]
    rtx, rtz = h[H_CT_X], h[H_CT_Z]
    wg, bg = h[H_WEIGHT] * h[H_GRAVITY], h[H_BUOYANCY] * h[H_GRAVITY]
    tx, tz = rotate(c, s, fxg, fzg, True)
    # Per unit change of (ur, wr), for changes of theta, u, w, W_X, W_Z: body X, Z and M (about the
    # CM) of the aero loads. d(ur, wr)/dtheta = (ww, -wu); d/dW_X = (c, s); d/dW_Z = (-s, c).
    d_ur = (ww, 1.0, 0.0, c, -s)
    d_wr = (-wu, 0.0, 1.0, s, c)
    ax = np.empty(5)
    az = np.empty(5)
    am = np.empty(5)
    # the fins' pitch-rate force nq = rho/2 V K_f q x_f (loads_at): its gradient in (ur, wr) through
    # V (dV/dur = ur/V; nq and its gradient vanish at V = 0, where the gradient is taken as zero) and
    # in q; its moment about the CM is -x_f nq
    xf = h[H_FIN_X]
    airspeed = math.sqrt(ur * ur + wr * wr)
    kq = 0.5 * rho * h[H_FIN_K] * xf  # nq = kq V q
    dnq_ur = kq * q * ur / airspeed if airspeed > 0.0 else 0.0
    dnq_wr = kq * q * wr / airspeed if airspeed > 0.0 else 0.0
    dnq_q = kq * airspeed
    for k in range(5):
        da = da_ur * d_ur[k] + da_wr * d_wr[k]
        dn = dn_ur * d_ur[k] + dn_wr * d_wr[k]
        dm = dm_ur * d_ur[k] + dm_wr * d_wr[k]
        dq = dnq_ur * d_ur[k] + dnq_wr * d_wr[k]
        ax[k], az[k], am[k] = da, dn + dq, dm + nz * da - nx * dn - xf * dq
    # Static and tether loads w.r.t. theta
    gx_th, gz_th = -wg * c, -wg * s
    bx_th, bz_th = bg * c, bg * s
    tx_th, tz_th = -tz, tx  # d/dth of the ground->body rotation
    fx_th = ax[0] + gx_th + bx_th + tx_th
    fz_th = az[0] + gz_th + bz_th + tz_th
    m_th = am[0] + (gzr * gx_th - gxr * gz_th) + (bzr * bx_th - bxr * bz_th) + (rtz * tx_th - rtx * tz_th)
    mx, mz, iy = h[H_MASS_X], h[H_MASS_Z], h[H_INERTIA]

    js[:, :] = 0.0
    js[0, 2], js[0, 3], js[0, 4] = s * u - c * w, -c, -s
    js[1, 2], js[1, 3], js[1, 4] = c * u + s * w, s, -c
    js[2, 5] = 1.0
    js[3, 2], js[3, 3], js[3, 4], js[3, 5] = fx_th / mx, ax[1] / mx, (ax[2] - mz * q) / mx, -mz * w / mx
    js[4, 2], js[4, 3], js[4, 4], js[4, 5] = fz_th / mz, (az[1] + mx * q) / mz, az[2] / mz, (mx * u + dnq_q) / mz
    js[5, 2] = m_th / iy
    js[5, 3] = (am[1] - (mx - mz) * w) / iy
    js[5, 4] = (am[2] - (mx - mz) * u) / iy
    js[5, 5] = -xf * dnq_q / iy

    jf[:, :] = 0.0
    # body tether force: tx = -c FX + s FZ, tz = -s FX - c FZ
    jf[3, 0], jf[3, 1] = -c / mx, s / mx
    jf[4, 0], jf[4, 1] = -s / mz, -c / mz
    jf[5, 0], jf[5, 1] = (rtz * -c - rtx * -s) / iy, (rtz * s - rtx * -c) / iy

    jw[:, :] = 0.0
    jw[3, 0], jw[3, 1] = ax[3] / mx, ax[4] / mx
    jw[4, 0], jw[4, 1] = az[3] / mz, az[4] / mz
    jw[5, 0], jw[5, 1] = am[3] / iy, am[4] / iy


def hull_jacobian(
    state: ArrayLike, wind: ArrayLike, rho: float, tether_force: ArrayLike, model: HullModel
) -> HullJacobian:
    """Analytic Jacobian of :func:`hull_derivative` at one state (for a monolithic Newton coupling).

    Same arguments as :func:`hull_derivative` (one state, not a batch). The coefficients' slopes are
    zero outside the trusted alpha range (the held end values); at zero airspeed the aerodynamic
    terms and their derivatives vanish (``q0 dalpha/du = -rho S w_rel / 2`` is regular there).
    """
    wx, wz = (float(v) for v in np.asarray(wind, dtype=float))
    fxg, fzg = (float(v) for v in np.asarray(tether_force, dtype=float))
    js, jf, jw = np.empty((6, 6)), np.empty((6, 2)), np.empty((6, 2))
    jacobian_into(model.constants(), np.ascontiguousarray(state, dtype=float), wx, wz, float(rho), fxg, fzg,
                  js, jf, jw)
    return HullJacobian(js, jf, jw)


@compiled
def confluence_point_at(h: NDArray[np.float64], X: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """Position (m) and velocity (m/s) of the confluence point CT in the ground frame: ``(x, z, v_x, v_z)``."""
    c, s = math.cos(X[2]), math.sin(X[2])
    rx, rz = h[H_CT_X], h[H_CT_Z]
    ox, oz = rotate(c, s, rx, rz, False)
    vx, vz = rotate(c, s, X[3] + X[5] * rz, X[4] - X[5] * rx, False)
    return X[0] + ox, X[1] + oz, vx, vz


@compiled
def hull_lowest_point_at(h: NDArray[np.float64], X: NDArray[np.float64]) -> float:
    """Height (m, ground frame, above the anchor) of the lowest point of the hull at state ``X``.

    The hull is its envelope, taken as the prolate spheroid of the hull's length and maximum diameter
    centred at half length on the axis, and the confluence point below it (the bridle's apex). A
    spheroid of semi-axes ``a`` (along the axis, unit vector ``e`` in the ground frame) and ``b``
    reaches ``sqrt(a^2 e_z^2 + b^2 (1 - e_z^2))`` below its centre. The fins are not included (their
    planform is not known): they add nothing below the envelope at small pitch.
    """
    c, s = math.cos(X[2]), math.sin(X[2])
    _, centre_z = rotate(c, s, h[H_ENVELOPE_X], h[H_ENVELOPE_Z], False)
    _, axis_z = rotate(c, s, 1.0, 0.0, False)
    a, b = h[H_SEMI_LENGTH], h[H_RADIUS]
    envelope = X[1] + centre_z - math.sqrt(a * a * axis_z * axis_z + b * b * (1.0 - axis_z * axis_z))
    _, ct_z = rotate(c, s, h[H_CT_X], h[H_CT_Z], False)
    return min(envelope, X[1] + ct_z)


@compiled
def confluence_jacobian_into(h: NDArray[np.float64], X: NDArray[np.float64], jp: NDArray[np.float64],
                             jv: NDArray[np.float64]) -> None:
    """``d position / d state`` and ``d velocity / d state`` of :func:`confluence_point_at`, each (2, 6)."""
    th, u, w, q = X[2], X[3], X[4], X[5]
    c, s = math.cos(th), math.sin(th)
    rx, rz = h[H_CT_X], h[H_CT_Z]
    ox, oz = rotate(c, s, rx, rz, False)
    vx, vz = rotate(c, s, u + q * rz, w - q * rx, False)
    jp[:, :] = 0.0
    jp[0, 0], jp[0, 2] = 1.0, oz
    jp[1, 1], jp[1, 2] = 1.0, -ox
    jv[:, :] = 0.0
    jv[0, 2], jv[0, 3], jv[0, 4], jv[0, 5] = vz, -c, -s, oz
    jv[1, 2], jv[1, 3], jv[1, 4], jv[1, 5] = -vx, s, -c, -ox


def confluence_point(state: ArrayLike, model: HullModel) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Position (m) and velocity (m/s) of the confluence point CT in the ground frame (Eq. 22).

    ``position = r_CM + R(theta) r``, ``velocity = v_CM + q x r`` with ``r`` the CM-to-CT lever arm
    (the note prints ``r_CG``; the rigid-body kinematics need the mass centre, the origin of the
    state). In body axes ``q x r = (q r_z, -q r_x)``. One state (6,) or a batch (6, n).
    The cable's top boundary condition projects this velocity on the top node's tangent/normal.
    """
    st = np.asarray(state, dtype=float)
    if st.ndim == 1:
        px, pz, vx, vz = confluence_point_at(model.constants(), np.ascontiguousarray(st))
        return np.array([px, pz]), np.array([vx, vz])
    points = [confluence_point_at(model.constants(), np.ascontiguousarray(st[:, j])) for j in range(st.shape[1])]
    values = np.array(points).T
    return values[:2], values[2:]


def confluence_point_jacobian(
    state: ArrayLike, model: HullModel
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(d position / d state, d velocity / d state)`` of :func:`confluence_point`, each (2, 6)."""
    jp, jv = np.empty((2, 6)), np.empty((2, 6))
    confluence_jacobian_into(model.constants(), np.ascontiguousarray(state, dtype=float), jp, jv)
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


@compiled
def moment_about_ct_at(h: NDArray[np.float64], theta: float, wind_speed: float, rho: float,
                       vertical_wind: float) -> float:
    """Moment about the confluence point (N m, nose-up +) of aero, weight and buoyancy, hull at rest.

    Eq. 23 done right: M_CT = M_CM - r_CT x F (the tether itself has no moment about CT).
    """
    _, _, _, _, fx, fz, mom = loads_at(h, theta, 0.0, 0.0, 0.0, wind_speed, vertical_wind, rho)
    return mom - (h[H_CT_Z] * fx - h[H_CT_X] * fz)


def _moment_about_ct(model: HullModel, theta: float, wind_speed: float, rho: float, vertical_wind: float = 0.0
                     ) -> float:
    return moment_about_ct_at(model.constants(), float(theta), float(wind_speed), float(rho), float(vertical_wind))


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
        return _moment_about_ct(model, t, u, rho, vertical)

    n = math.ceil(limit_deg / step_deg)
    grid = np.radians(step_deg) * np.arange(n + 1)
    f0 = f(0.0)
    theta: float | None = None
    if f0 == 0.0:
        theta = 0.0
    else:
        sign = 1.0 if f0 > 0.0 else -1.0  # the direction the moment turns a level hull
        values = np.array([_moment_about_ct(model, sign * g, u, rho, vertical) for g in grid])
        crossed = np.nonzero(sign * values <= 0.0)[0]
        if crossed.size:
            k = int(crossed[0])
            lo, hi = sorted((sign * grid[k - 1], sign * grid[k]))
            # scipy's Brent step for step (tether_sim.roots): importing scipy.optimize cost every run,
            # the node's start among them, 0.2-0.5 s
            theta = brentq(f, lo, hi, xtol=1e-14, rtol=1e-13, maxiter=200)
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
    c, s, aa, nn, _, _, _ = loads_at(model.constants(), theta, 0.0, 0.0, 0.0, u, vertical, rho)
    # Aero in ground axes; weight and buoyancy are vertical whatever the pitch, so add them in the
    # ground frame directly (exact zero-wind answer: no rotation round-off).
    gx, gz = rotate(c, s, aa, nn, False)
    sum_x, sum_z = gx, gz + model.net_lift
    tension = math.hypot(sum_x, sum_z)
    phi = math.atan2(sum_z, sum_x)
    h = 1e-6
    slope = _moment_about_ct(model, theta + h, u, rho, vertical) - _moment_about_ct(model, theta - h, u, rho, vertical)
    alpha = float(air_data([0.0, 0.0, theta, 0.0, 0.0, 0.0], [u, vertical])[0])
    offset = np.array(rotate(c, s, *model.r_ct, False))
    moment = _moment_about_ct(model, theta, u, rho, vertical)
    return HullTrim(
        u, rho, theta, alpha, tension, phi, np.array([-sum_x, -sum_z]), offset, slope / (2 * h), True,
        "force balance at the given pitch", moment,
    )
