"""One implicit step of the tether, alone or carrying the hull: residual, Jacobian and Newton, compiled.

The unknowns of a step are the new level ``z = [Y_0 .. Y_{N-1}]`` (the tether alone, its top
following a prescribed ground velocity) or ``z = [Y_0 .. Y_{N-1}, X]`` (the tether with the hull's
six states, its top moving with the confluence point). The equations are assembled here from the
physics of their own modules, each compiled once (:mod:`tether_sim.jit`):

* the tether's anchor (the winch drum's exit: reeled at ``L_dot``, :func:`reel_to`), box and top rows
  (:mod:`tether_sim.cable`, the module docstring there), the
  ground's force among the loads when there is one (each node meets it at the theta integral of its
  own vertical velocity from its old height, so the contact stays inside the band);
* the hull rows, ``(X^{k+1} - X^k)/dt = theta f(X^{k+1}, F^{k+1}) + (1 - theta) f(X^k, F^k)``
  with the tether's force ``F = -T(eps_top) (cos phi_top, sin phi_top)`` on the hull
  (:mod:`tether_sim.hull`, :mod:`tether_sim.system` for the coupling's derivation);
* the wind at every tether node and at the hull, and the air density, sampled at the positions of
  the current Newton iterate (:mod:`tether_sim.wind`, :mod:`tether_sim.atmosphere`); their
  dependence on position is left out of the Jacobian, which keeps it banded.

Newton (:func:`implicit_step`): LU with partial pivoting, node by node on the box scheme's blocks
(:func:`tether_sim.newton.box_lu`), a backtracking line search that halves the update until the
scaled residual norm decreases (a full step can jump back and forth across the slack knee of the
tension law), and convergence when the last full update and the residual *at the returned state*
are both below ``sim.newton_tolerance`` in scaled units (velocities in m/s, angles in rad, strain in
units of 1e-3, hull states in SI). Everything runs in compiled code on preallocated work arrays
(:class:`StepSolver`): no Python and no allocation inside a step. A step that fails is halved by
:func:`advance_subdivided`, the one subdivision routine of the tether alone and the coupled system.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .atmosphere import density_at
from .cable import (
    C_DS,
    C_DS_OLD,
    C_LENGTH,
    C_MASS,
    C_NODES,
    C_REEL_NEW,
    C_REEL_OLD,
    NODE_TERMS,
    PHI,
    STRAIN_SCALE,
    T_DT,
    T_T,
    CableProperties,
    anchor_rows,
    box_rows_into,
    cable_band_into,
    end_force_at,
    environment_into,
    ground_base_into,
    ground_terms_into,
    node_terms_into,
    old_level_rows,
    positions_into,
    residual_scale_into,
    top_band_into,
    top_rows,
)
from .hull import (
    HULL_CONSTANTS,
    HullModel,
    confluence_jacobian_into,
    confluence_point_at,
    derivative_into,
    jacobian_into,
)
from .jit import compiled
from .newton import box_factor_size, box_lu, box_lu_solve, scaled_max
from .wind import WindKernel, winds_into

Array = NDArray[np.float64]

HULL_STATES = 6
TETHER_BANDS = (5, 5)
"""(lower, upper) bandwidths of the tether-alone Jacobian."""
COUPLED_BANDS = (7, 7)
"""(lower, upper) bandwidths of the coupled Jacobian: the top rows reach six columns into the hull
block and the hull rows reach back to the top node's angle and strain."""


class SolverSpec(NamedTuple):
    """The constants of one implicit step, for compiled code (:class:`StepSolver` builds it)."""

    with_hull: bool
    cable: Array  # CableProperties.constants()
    atmosphere: Array  # CableProperties.atmosphere_constants()
    hull: Array  # HullModel.constants(), or zeros for the tether alone
    theta: float  # the time off-centring (sim.theta)
    tolerance: float  # Newton's, on the scaled update and residual (sim.newton_tolerance)
    max_iterations: int  # full Newton steps (sim.newton_max_iterations)
    line_search_halvings: int  # the backtracking line search's budget
    kl: int  # the Jacobian's lower bandwidth
    ku: int  # and upper


class StepWork(NamedTuple):
    """The work arrays of :func:`implicit_step` for one tether (``N`` nodes) and hull: ``n = 4 N`` unknowns, or
    ``4 N + 6`` with the hull (:class:`StepSolver` makes them; nothing inside a step allocates)."""

    level: Array  # (n,) the new level: the Newton iterate, the converged level at the end
    trial: Array  # (n,) the line search's trial iterate
    residual: Array  # (n,) R at the iterate
    residual_trial: Array  # (n,) R at the trial iterate
    update: Array  # (n,) the Newton update
    residual_weights: Array  # (n,) scales of the rows (cable.residual_scale_into; the hull's: dt)
    update_weights: Array  # (n,) scales of the unknowns (1 per m/s and rad, 1/STRAIN_SCALE per strain)
    jacobian: Array  # (kl + ku + 1, n) the banded Jacobian, ab[ku + i - j, j] = J[i, j]
    pivots: NDArray[np.int64]  # (n,) the LU's row interchanges (newton.box_lu)
    terms: Array  # (N, NODE_TERMS) the node terms at the last evaluation (cable.node_terms_into)
    nodes: Array  # (6, N) node x, z (m), density (kg/m^3), wind x, z (m/s), the ground base (m)
    old_rows: Array  # (N - 1, 4) the old level's share of the box rows (cable.old_level_rows)
    scratch: Array  # (4 (N - 1),) scratch of cable.old_level_rows
    f_old: Array  # (6,) the hull's rates at the old level
    f_new: Array  # (6,) the hull's rates at the iterate
    hull_inputs: Array  # (9,) the hull's inputs at the iterate kept for the Jacobian (the _WX .. _VZ slots)
    hull_jacobian: Array  # (6, 6) df/dX of the hull (hull.jacobian_into)
    force_jacobian: Array  # (6, 2) df/dF, F the tether's force on the hull
    wind_jacobian: Array  # (6, 2) df/dW, W the wind at the hull
    point_jacobian: Array  # (2, 6) d(confluence point)/dX (hull.confluence_jacobian_into)
    velocity_jacobian: Array  # (2, 6) d(confluence point's velocity)/dX
    point: Array  # (4, 1) the hull's position and its wind, for wind.winds_into
    factors: Array  # the LU factors (newton.box_factor_size)
    cached_level: Array  # (n,) the last converged level: the next step's old level
    cached: Array  # (4,) [valid (1.0), its time (s), its spacing (m), its reel speed (m/s)]
    cached_terms: Array  # (N, NODE_TERMS) the node terms evaluated at the last converged level
    cached_rates: Array  # (6,) the hull's rates at the last converged level


# Slots of the per-iterate hull inputs kept for the Jacobian (StepWork.hull_inputs).
_WX, _WZ, _RHO, _FX, _FZ, _T_TOP, _DT_TOP, _VX, _VZ = range(9)


@compiled
def _evaluate(spec: SolverSpec, work: StepWork, z: Array, Y_old: Array, X_old: Array, t_new: float, dt: float,
              velocity: Array, wind: WindKernel, R: Array) -> None:
    """The residual of the step at the iterate ``z`` into ``R``; keeps in ``work`` what the Jacobian reuses.

    ``velocity`` (m/s, ground): the prescribed top velocity (tether alone), or the drift correction
    added to the confluence point's velocity (with the hull). The old level's share is in ``work``
    (:func:`_old_level_into`).
    """
    with_hull, c, atmosphere, h, theta = spec.with_hull, spec.cable, spec.atmosphere, spec.hull, spec.theta
    old_rows, f_old, terms, nodes = work.old_rows, work.f_old, work.terms, work.nodes
    hull_inputs, f_new, point = work.hull_inputs, work.f_new, work.point
    n_nodes = Y_old.shape[0]
    n_cable = 4 * n_nodes
    Y = z[:n_cable].reshape((n_nodes, 4))
    positions_into(Y, c[C_DS], nodes[0], nodes[1])
    environment_into(nodes[0], nodes[1], t_new, wind, atmosphere, nodes[2], nodes[3], nodes[4])
    node_terms_into(Y, nodes[2], nodes[3], nodes[4], c, terms)
    ground_terms_into(Y, nodes[5], theta * dt, c, True, terms)  # nodes[5]: from the old level (implicit_step)
    R[0], R[1] = anchor_rows(Y, c[C_REEL_NEW])  # the drum's exit: u_0 = (1 + eps_0) L_dot, v_0 = 0
    box_rows_into(Y, Y_old, terms, old_rows, c[C_MASS], c[C_DS], dt, theta, c[C_REEL_NEW], R, 2)
    vx, vz = velocity[0], velocity[1]
    if with_hull:
        X = z[n_cable:]
        _, _, ct_vx, ct_vz = confluence_point_at(h, X)
        vx, vz = ct_vx + velocity[0], ct_vz + velocity[1]
    hull_inputs[_VX], hull_inputs[_VZ] = vx, vz
    R[n_cable - 2], R[n_cable - 1] = top_rows(Y, vx, vz)
    if with_hull:
        X = z[n_cable:]
        point[0, 0], point[1, 0] = X[0], X[1]
        winds_into(wind, point[0], point[1], t_new, -1, point[2], point[3])
        wx, wz = point[2, 0], point[3, 0]
        rho = density_at(atmosphere, X[1])
        tension, d_tension = terms[n_nodes - 1, T_T], terms[n_nodes - 1, T_DT]
        phi = Y[n_nodes - 1, PHI]
        fx, fz = end_force_at(tension, phi, True)
        hull_inputs[_WX], hull_inputs[_WZ], hull_inputs[_RHO] = wx, wz, rho
        hull_inputs[_FX], hull_inputs[_FZ], hull_inputs[_T_TOP], hull_inputs[_DT_TOP] = fx, fz, tension, d_tension
        derivative_into(h, X, wx, wz, rho, fx, fz, f_new)
        for i in range(HULL_STATES):
            R[n_cable + i] = (X[i] - X_old[i]) / dt - theta * f_new[i] - (1.0 - theta) * f_old[i]


@compiled
def _jacobian(spec: SolverSpec, work: StepWork, z: Array, Y_old: Array, dt: float) -> None:
    """The Jacobian at the iterate last passed to :func:`_evaluate`, into banded storage ``ab = work.jacobian``
    (cleared here).

    The one place the step's Jacobian is assembled: ``ab[ku + i - j, j] = J[i, j]`` (rows as in
    :func:`_evaluate`, unknowns node by node, then the hull's), factored by :func:`tether_sim.newton.box_lu`,
    which needs every entry of a box's rows in its two nodes' columns (and of the top and hull rows in the
    top node's and the hull's).
    """
    with_hull, theta, c, h, ku = spec.with_hull, spec.theta, spec.cable, spec.hull, spec.ku
    terms, hull_inputs, ab = work.terms, work.hull_inputs, work.jacobian
    js, jf, jw, jp, jv = work.hull_jacobian, work.force_jacobian, work.wind_jacobian, work.point_jacobian, \
        work.velocity_jacobian
    n_nodes = Y_old.shape[0]
    n_cable = 4 * n_nodes
    Y = z[:n_cable].reshape((n_nodes, 4))
    ab[:, :] = 0.0
    diagonal = ku  # ab[ku + i - j, j] = J[i, j]: the block LU factors elsewhere, so the band has no fill-in rows
    cable_band_into(Y, Y_old, terms, c[C_MASS], c[C_DS], dt, theta, c[C_REEL_NEW], ab, diagonal)
    top_band_into(Y, hull_inputs[_VX], hull_inputs[_VZ], ab, diagonal)
    if not with_hull:
        return
    X = z[n_cable:]
    phi = Y[n_nodes - 1, PHI]
    cs, sn = math.cos(phi), math.sin(phi)
    # top rows: u_top - v_CT . t_top = 0, v_top - v_CT . n_top = 0 (v_CT depends on the hull)
    confluence_jacobian_into(h, X, jp, jv)
    for k in range(HULL_STATES):
        col = n_cable + k
        ab[diagonal + (n_cable - 2) - col, col] += -(cs * jv[0, k] + sn * jv[1, k])
        ab[diagonal + (n_cable - 1) - col, col] += -(-sn * jv[0, k] + cs * jv[1, k])
    # hull rows: I/dt - theta df/dX, and -theta df/dF dF/d(phi_top, eps_top)
    jacobian_into(h, X, hull_inputs[_WX], hull_inputs[_WZ], hull_inputs[_RHO], hull_inputs[_FX], hull_inputs[_FZ],
                  js, jf, jw)
    tension, d_tension = hull_inputs[_T_TOP], hull_inputs[_DT_TOP]
    dforce_dphi_x, dforce_dphi_z = tension * sn, -tension * cs
    dforce_deps_x, dforce_deps_z = -d_tension * cs, -d_tension * sn
    for i in range(HULL_STATES):
        row = n_cable + i
        for k in range(HULL_STATES):
            ab[diagonal + i - k, n_cable + k] += (1.0 / dt if i == k else 0.0) - theta * js[i, k]
        by_phi = jf[i, 0] * dforce_dphi_x + jf[i, 1] * dforce_dphi_z
        by_eps = jf[i, 0] * dforce_deps_x + jf[i, 1] * dforce_deps_z
        ab[diagonal + row - (n_cable - 2), n_cable - 2] += -theta * by_phi
        ab[diagonal + row - (n_cable - 1), n_cable - 1] += -theta * by_eps


@compiled
def _squared_norm(values: Array, weights: Array) -> float:
    total = 0.0
    for i in range(values.size):
        v = values[i] * weights[i]
        total += v * v
    return total


CHORD_CONTRACTION = 0.2
"""A Newton iteration that reuses the factors of the step's first Jacobian (a chord step) is taken
only if it cuts the scaled residual norm at least this much; otherwise the Jacobian is rebuilt at the
current iterate and the iteration repeated as full Newton. After a full Newton step from the
predictor the chord step is as good as a fresh one (the Jacobian moved by the predictor's error,
O(dt^3)), so a step costs one factorisation and two iterations; 0.2 catches the steps where it is
not (a slack knee, a gust front)."""


@compiled
def _factor(spec: SolverSpec, work: StepWork, z: Array, Y_old: Array, X_old: Array, t_new: float, dt: float,
            velocity: Array, wind: WindKernel) -> bool:
    """Evaluate at ``z`` (for the Jacobian's context), build the Jacobian there and factor it; False if singular."""
    _evaluate(spec, work, z, Y_old, X_old, t_new, dt, velocity, wind, work.residual)
    _jacobian(spec, work, z, Y_old, dt)
    return box_lu(work.jacobian, spec.kl, spec.ku, HULL_STATES if spec.with_hull else 0, work.pivots, work.factors)


@compiled
def _keep_level(z: Array, t: float, c: Array, work: StepWork) -> None:
    """Keep what the last evaluation computed at the converged level: the next step's old level (with the
    spacing and reel speed it was converged with)."""
    terms, rates, cached_level, cached = work.terms, work.f_new, work.cached_level, work.cached
    cached_terms, cached_rates = work.cached_terms, work.cached_rates
    cached_level[:] = z
    cached_terms[:, :] = terms
    cached_rates[:] = rates
    cached[0], cached[1], cached[2], cached[3] = 1.0, t, c[C_DS], c[C_REEL_NEW]


@compiled
def _old_level_into(spec: SolverSpec, work: StepWork, Y_old: Array, X_old: Array, t_old: float, dt: float,
                    wind: WindKernel, reuse: bool) -> None:
    """The old level's share of a step ``dt`` (s) from ``(Y_old, X_old)`` at ``t_old`` (s), into ``work``: the
    box rows' old part, the new level's ground base and, with the hull, ``f(X^k, F^k)``; what :func:`_evaluate`
    then needs of the old level. ``reuse``: the node terms and hull rates kept at the last converged level
    (:func:`_keep_level`) are the old level's (the caller checked that they are)."""
    with_hull, c, atmosphere, h, theta = spec.with_hull, spec.cable, spec.atmosphere, spec.hull, spec.theta
    terms, nodes, old_rows, scratch, f_old, point = work.terms, work.nodes, work.old_rows, work.scratch, work.f_old, \
        work.point
    cached_terms, cached_rates = work.cached_terms, work.cached_rates
    n_nodes = Y_old.shape[0]
    positions_into(Y_old, c[C_DS_OLD], nodes[0], nodes[1])
    if reuse:
        # the wind's terms are those of the last evaluation; the ground's are the old level's own (at its
        # integrated heights), as without reuse
        ground_terms_into(Y_old, nodes[1], 0.0, c, True, cached_terms)
        old_level_rows(Y_old, cached_terms, c[C_MASS], c[C_DS_OLD], theta, c[C_REEL_OLD], old_rows, scratch)
        f_old[:] = cached_rates
    else:
        environment_into(nodes[0], nodes[1], t_old, wind, atmosphere, nodes[2], nodes[3], nodes[4])
        node_terms_into(Y_old, nodes[2], nodes[3], nodes[4], c, terms)
        ground_terms_into(Y_old, nodes[1], 0.0, c, True, terms)
        old_level_rows(Y_old, terms, c[C_MASS], c[C_DS_OLD], theta, c[C_REEL_OLD], old_rows, scratch)
    # where the new level meets the ground: the theta time integral of each node's own vertical velocity
    # from its old height (cable.ground_terms_into), z* = nodes[5] + theta dt z_dot^{k+1}
    ground_base_into(Y_old, nodes[1], dt, theta, c[C_REEL_OLD], c[C_REEL_NEW], nodes[5])
    if with_hull and not reuse:
        point[0, 0], point[1, 0] = X_old[0], X_old[1]
        winds_into(wind, point[0], point[1], t_old, -1, point[2], point[3])
        wx, wz = point[2, 0], point[3, 0]
        rho = density_at(atmosphere, X_old[1])
        tension = terms[n_nodes - 1, T_T]
        phi = Y_old[n_nodes - 1, PHI]
        fx, fz = end_force_at(tension, phi, True)
        derivative_into(h, X_old, wx, wz, rho, fx, fz, f_old)


@compiled
def implicit_step(spec: SolverSpec, work: StepWork, Y_old: Array, X_old: Array, t_old: float, t_new: float,
                  guess: Array, velocity: Array, wind: WindKernel, reuse_old_level: bool) -> tuple[bool, int, int]:
    """Solve one step from the old level ``(Y_old, X_old)`` at ``t_old`` to ``t_new`` (s), from ``guess``.

    Returns ``(converged, Newton iterations, worst row)``; the new level is in ``work.level``. ``spec``: the
    step's constants; ``work``: the arrays of :class:`StepSolver`. The old level's share of the equations
    is computed once (:func:`_old_level_into`), with the wind and density at the old positions and time;
    when the old level is the one the previous call converged to (same state, bit for bit, same time, and
    ``reuse_old_level``: the same wind), the node terms and hull rates that call evaluated there are reused instead of
    recomputed.

    Newton builds the Jacobian at the predictor and takes a step with the backtracking line search.
    If that step was taken in full, the second iteration first tries the same LU factors (a chord
    step), kept if it cuts the residual by :data:`CHORD_CONTRACTION` or better; otherwise, and in every
    later iteration, the Jacobian is rebuilt at the current iterate (full Newton, exactly as without
    chord steps: ``max_iterations`` counts full steps only). Convergence is tested the same way either
    way: the last update and the residual at the returned state both below ``tolerance`` (scaled).
    """
    c, tolerance, max_iterations, line_search_halvings = spec.cable, spec.tolerance, spec.max_iterations, \
        spec.line_search_halvings
    z, trial, R, R_trial, update = work.level, work.trial, work.residual, work.residual_trial, work.update
    residual_weights, update_weights, pivots, factors = work.residual_weights, work.update_weights, work.pivots, \
        work.factors
    cached_level, cached = work.cached_level, work.cached
    dt = t_new - t_old
    n_nodes = Y_old.shape[0]
    n_cable = 4 * n_nodes
    # the old level: box rows' share and, with the hull, f(X^k, F^k)
    # (the kept level was converged with the spacing and reel speed that are now the old level's: c[C_DS] then)
    reuse = (reuse_old_level and cached[0] != 0.0 and cached[1] == t_old and cached[2] == c[C_DS_OLD]
             and cached[3] == c[C_REEL_OLD])
    if reuse:
        for i in range(n_cable):
            if cached_level[i] != Y_old.flat[i]:
                reuse = False
                break
        for i in range(X_old.size):
            if cached_level[n_cable + i] != X_old[i]:
                reuse = False
                break
    _old_level_into(spec, work, Y_old, X_old, t_old, dt, wind, reuse)
    cached[0] = 0.0  # valid again only if this step converges
    # scales of the rows and unknowns
    residual_scale_into(c[C_MASS], dt, residual_weights[:n_cable])
    for j in range(n_nodes):
        update_weights[4 * j] = update_weights[4 * j + 1] = update_weights[4 * j + 2] = 1.0
        update_weights[4 * j + 3] = 1.0 / STRAIN_SCALE
    for i in range(n_cable, z.size):
        residual_weights[i] = dt
        update_weights[i] = 1.0
    z[:] = guess
    if not _factor(spec, work, z, Y_old, X_old, t_new, dt, velocity, wind):
        return False, 0, scaled_max(R, residual_weights)[1]
    fresh = True  # the factors are those of the Jacobian at the current iterate
    chord = False  # may the next iteration be a chord step (only once, right after a full first step)?
    r_max, worst = scaled_max(R, residual_weights)
    iterations = 0  # linear solves taken (reported)
    newton_steps = 0  # full Newton steps (the budget, as without chord steps)
    while newton_steps < max_iterations:
        if not np.isfinite(r_max):
            break
        for i in range(z.size):
            update[i] = -R[i]
        box_lu_solve(z.size, z.size - n_cable, pivots, factors, update)
        norm = _squared_norm(R, residual_weights)
        u_max, _ = scaled_max(update, update_weights)
        if not fresh:
            # chord step: take it in full if it contracts well enough, else rebuild the Jacobian here and go
            # on exactly as full Newton would have
            if chord and np.isfinite(u_max):
                chord = False
                for i in range(z.size):
                    trial[i] = z[i] + update[i]
                _evaluate(spec, work, trial, Y_old, X_old, t_new, dt, velocity, wind, R_trial)
                t_max, t_worst = scaled_max(R_trial, residual_weights)
                if np.isfinite(t_max) and (
                    t_max <= tolerance
                    or _squared_norm(R_trial, residual_weights) <= CHORD_CONTRACTION * CHORD_CONTRACTION * norm
                ):
                    iterations += 1  # an accepted chord step is reported; a refused one is not, and neither counts
                    # against the budget of full steps
                    z[:] = trial
                    R[:] = R_trial
                    r_max, worst = t_max, t_worst
                    if u_max <= tolerance and r_max <= tolerance:
                        _keep_level(z, t_new, c, work)
                        return True, iterations, worst
                    continue
            if not _factor(spec, work, z, Y_old, X_old, t_new, dt, velocity, wind):
                break
            fresh = True
            continue
        iterations += 1
        newton_steps += 1
        if not np.isfinite(u_max):
            break
        # full Newton step with a backtracking line search
        step = 1.0
        t_max, t_worst = np.inf, 0
        for _ in range(line_search_halvings):
            for i in range(z.size):
                trial[i] = z[i] + step * update[i]
            _evaluate(spec, work, trial, Y_old, X_old, t_new, dt, velocity, wind, R_trial)
            t_max, t_worst = scaled_max(R_trial, residual_weights)
            if np.isfinite(t_max) and (
                t_max <= tolerance or _squared_norm(R_trial, residual_weights) < (1.0 - 1e-4 * step) * norm
            ):
                break
            step *= 0.5
        z[:] = trial
        R[:] = R_trial
        r_max, worst = t_max, t_worst
        fresh = False  # the factors now belong to the previous iterate
        chord = newton_steps == 1 and step == 1.0  # a chord step may follow a full first step only
        if step == 1.0 and u_max <= tolerance and r_max <= tolerance:
            _keep_level(z, t_new, c, work)
            return True, iterations, worst
    if np.isfinite(r_max):
        worst = scaled_max(R, residual_weights)[1]
    return False, iterations, worst


@compiled
def predict_into(current: Array, previous: Array, step_previous: float, earlier: Array, step_earlier: float,
                 levels: int, dt: float, out: Array) -> None:
    """Newton's first guess for the level ``dt`` ahead: the polynomial through the last levels.

    ``levels`` = 1: the current state; 2: linear through ``previous`` (``step_previous`` before
    ``current``); 3: quadratic through ``earlier`` (``step_earlier`` before ``previous``) as well. A
    quadratic guess errs by O(dt^3), which saves a Newton iteration per step against the linear one
    on smooth motion.
    """
    if levels <= 1:
        out[:] = current
        return
    if levels == 2:
        ratio = dt / step_previous
        for i in range(current.size):
            out[i] = current[i] + ratio * (current[i] - previous[i])
        return
    # Lagrange interpolation through (t=-h1-h0, y0), (-h1, y1), (0, current), evaluated at t = dt
    t0, t1 = -step_previous - step_earlier, -step_previous
    l0 = (dt - t1) * dt / ((t0 - t1) * t0)
    l1 = (dt - t0) * dt / ((t1 - t0) * t1)
    l2 = (dt - t0) * (dt - t1) / (t0 * t1)
    for i in range(current.size):
        out[i] = l0 * earlier[i] + l1 * previous[i] + l2 * current[i]


@compiled
def reel_to(c: Array, length: float, speed: float) -> None:
    """The next step's new level on a reeled tether: deployed unstretched ``length`` (m) and reel speed
    ``speed`` (m/s, + pays out) at its end; the current new level (spacing, speed) becomes its old one."""
    nodes = round(c[C_NODES])
    c[C_DS_OLD], c[C_REEL_OLD] = c[C_DS], c[C_REEL_NEW]
    c[C_DS], c[C_REEL_NEW], c[C_LENGTH] = length / (nodes - 1), speed, length


@compiled
def hold_length(c: Array) -> None:
    """The next step keeps the current length at reel speed 0 (a step taken without a winch's motion): after a
    reeled step the current level's spacing and speed become the old level's. Nothing changes on a tether
    that is not being reeled (its constants stay bit for bit, so a kept old level is still recognised)."""
    if c[C_DS_OLD] != c[C_DS] or c[C_REEL_OLD] != 0.0 or c[C_REEL_NEW] != 0.0:
        c[C_DS_OLD], c[C_REEL_OLD] = c[C_DS], c[C_REEL_NEW]
        c[C_REEL_NEW] = 0.0


@compiled
def reel_state(c: Array) -> tuple[float, float, float, float, float]:
    """The winch's slots of the constants ``c`` (spacings, reel speeds, length), for :func:`set_reel_state`."""
    return c[C_DS], c[C_DS_OLD], c[C_REEL_OLD], c[C_REEL_NEW], c[C_LENGTH]


@compiled
def set_reel_state(c: Array, state: tuple[float, float, float, float, float]) -> None:
    """Put back what :func:`reel_state` kept (a failed step leaves the winch's constants as they were)."""
    c[C_DS], c[C_DS_OLD], c[C_REEL_OLD], c[C_REEL_NEW], c[C_LENGTH] = state


@dataclass(frozen=True)
class ReelSegment:
    """The winch's motion over one step: reel speed linear in time from ``speed_old`` at ``t_old`` to
    ``speed_new`` at ``t_new`` (s, m/s), the length its exact integral (the trapezoid over the whole step),
    so a subdivided step meets the winch at the same length and speed at its end."""

    t_old: float
    length_old: float
    speed_old: float
    t_new: float
    length_new: float
    speed_new: float

    def at(self, t: float) -> tuple[float, float]:
        """Deployed length (m) and reel speed (m/s) at ``t`` (s) inside the step."""
        if t >= self.t_new:
            return self.length_new, self.speed_new
        tau = t - self.t_old
        slope = (self.speed_new - self.speed_old) / (self.t_new - self.t_old)
        return self.length_old + tau * self.speed_old + 0.5 * slope * tau * tau, self.speed_old + slope * tau


class StepFailureError(RuntimeError):
    """Newton did not converge on one (sub)step; ``index`` is the unknown with the largest scaled residual."""

    def __init__(self, time_s: float, index: int) -> None:
        super().__init__(f"Newton iteration did not converge (t = {time_s:.6g} s, unknown {index})")
        self.time_s = time_s
        self.index = index


@dataclass
class StepStats:
    """Solver statistics accumulated over a run."""

    steps: int = 0
    newton_iterations: int = 0
    subdivisions: int = 0


@compiled
def advance_level(spec: SolverSpec, work: StepWork, history: tuple, current: Array, t_old: float, t_new: float,
                  velocity: Array, wind: WindKernel, same_wind: bool) -> tuple[bool, int, int]:
    """Advance the flat level ``current = [Y, X]`` from ``t_old`` to ``t_new`` (s) in place; the predictor's
    ``history`` = ``(levels (2, n), steps (2,), count (1,), guess (n,))`` moves on with it.

    Returns ``(converged, Newton iterations, worst unknown)``; on failure nothing changes.
    ``same_wind``: the wind is the one of the previous call (its old-level terms may be reused).
    """
    levels, steps, count, guess = history
    dt = t_new - t_old
    predict_into(current, levels[1], steps[1], levels[0], steps[0], 1 + count[0], dt, guess)
    n_cable = current.size - (HULL_STATES if spec.with_hull else 0)
    Y_old = current[:n_cable].reshape((n_cable // 4, 4))
    X_old = current[n_cable:]
    converged, iterations, worst = implicit_step(spec, work, Y_old, X_old, t_old, t_new, guess, velocity, wind,
                                                 same_wind)
    if converged:
        levels[0, :] = levels[1, :]
        steps[0] = steps[1]
        levels[1, :] = current
        steps[1] = dt
        count[0] = min(count[0] + 1, 2)
        current[:] = work.level
    return converged, iterations, worst


@compiled
def advance_reeled(spec: SolverSpec, work: StepWork, history: tuple, current: Array, t_old: float, t_new: float,
                   velocity: Array, wind: WindKernel, same_wind: bool, reeled: bool, length: float,
                   speed: float) -> tuple[bool, int, int]:
    """:func:`advance_level` with the winch: the step ends at deployed ``length`` (m) and reel speed ``speed``
    (m/s) when ``reeled`` (:func:`reel_to`), else it keeps the length (:func:`hold_length`); a step that
    fails leaves the winch's constants as they were (:func:`set_reel_state`), as it leaves the level."""
    saved = reel_state(spec.cable)
    if reeled:
        reel_to(spec.cable, length, speed)
    else:
        hold_length(spec.cable)
    converged, iterations, worst = advance_level(spec, work, history, current, t_old, t_new, velocity, wind,
                                                 same_wind)
    if not converged:
        set_reel_state(spec.cable, saved)
    return converged, iterations, worst


class StepSolver:
    """The work space of :func:`implicit_step` for one tether (and hull), and the predictor's history.

    ``model`` None: the tether alone. Holds the last two accepted levels and the steps between them,
    for :func:`predict_into`; :meth:`forget` drops them (a new state that is not on the trajectory).
    """

    def __init__(self, props: CableProperties, theta: float, tolerance: float, max_iterations: int,
                 model: HullModel | None = None, line_search_halvings: int = 12) -> None:
        nodes = props.nodes
        with_hull = model is not None
        self.size = n = 4 * nodes + (HULL_STATES if with_hull else 0)
        kl, ku = COUPLED_BANDS if with_hull else TETHER_BANDS
        self.spec = SolverSpec(
            # the solver's own copy of the tether's constants: a winch changes its spacing and reel speed (reel_to)
            with_hull, props.constants().copy(), props.atmosphere_constants(),
            model.constants() if model is not None else np.zeros(HULL_CONSTANTS), float(theta), float(tolerance),
            int(max_iterations), int(line_search_halvings), kl, ku,
        )
        self.work = StepWork(
            level=np.zeros(n), trial=np.zeros(n), residual=np.zeros(n), residual_trial=np.zeros(n),
            update=np.zeros(n), residual_weights=np.zeros(n), update_weights=np.zeros(n),
            jacobian=np.zeros((kl + ku + 1, n)), pivots=np.zeros(n, dtype=np.int64),
            terms=np.zeros((nodes, NODE_TERMS)), nodes=np.zeros((6, nodes)), old_rows=np.zeros((nodes - 1, 4)),
            scratch=np.zeros(4 * (nodes - 1)), f_old=np.zeros(HULL_STATES), f_new=np.zeros(HULL_STATES),
            hull_inputs=np.zeros(9), hull_jacobian=np.zeros((6, 6)), force_jacobian=np.zeros((6, 2)),
            wind_jacobian=np.zeros((6, 2)), point_jacobian=np.zeros((2, 6)), velocity_jacobian=np.zeros((2, 6)),
            point=np.zeros((4, 1)), factors=np.zeros(box_factor_size(n, n - 4 * nodes)),
            cached_level=np.zeros(n), cached=np.zeros(4), cached_terms=np.zeros((nodes, NODE_TERMS)),
            cached_rates=np.zeros(HULL_STATES),
        )
        self._last_wind: WindKernel | None = None
        self.history = (np.zeros((2, n)), np.zeros(2), np.zeros(1, dtype=np.int64), np.zeros(n))
        self.stats = StepStats()

    def forget(self) -> None:
        """Drop the predictor's history and the kept old level (the state was replaced)."""
        self.history[2][0] = 0
        self.work.cached[0] = 0.0

    # -- the winch's moving boundary (docs/model.md §1.5) ---------------------------------------
    @property
    def length(self) -> float:
        """Deployed unstretched length (m) of the current level."""
        return float(self.spec.cable[C_LENGTH])

    @property
    def reel_speed(self) -> float:
        """Reel speed (m/s, + pays out) at the current level."""
        return float(self.spec.cable[C_REEL_NEW])

    def reel_to(self, length: float, speed: float) -> None:
        """The next step ends at deployed ``length`` (m) and reel speed ``speed`` (m/s): :func:`reel_to`."""
        reel_to(self.spec.cable, float(length), float(speed))

    def reel_snapshot(self) -> tuple[float, ...]:
        """The reel constants (:func:`reel_state`), for :meth:`restore_reel`."""
        return reel_state(self.spec.cable)  # Python floats already (a compiled function's tuple)

    def restore_reel(self, snapshot: tuple[float, ...]) -> None:
        set_reel_state(self.spec.cable, snapshot)

    def reel_segment(self, t_old: float, t_new: float, reel: tuple[float, float] | None) -> ReelSegment | None:
        """The winch's motion over a step ``t_old -> t_new`` (s) from the current level to ``reel`` = (deployed
        length m, reel speed m/s) at its end; None without a reel (the length stays)."""
        if reel is None:
            return None
        return ReelSegment(float(t_old), self.length, self.reel_speed, float(t_new), float(reel[0]), float(reel[1]))

    def set_length(self, length: float, speed: float = 0.0) -> None:
        """A new state at deployed ``length`` (m), reeling at ``speed`` (m/s): both levels' constants (a reset)."""
        ds = float(length) / (self.spec.cable[C_NODES] - 1.0)
        set_reel_state(self.spec.cable, (ds, ds, float(speed), float(speed), float(length)))
        self.forget()

    def same_wind(self, wind: WindKernel) -> bool:
        """True when ``wind`` is the very kernel of the previous step (then its old level may be reused)."""
        same = wind is self._last_wind
        self._last_wind = wind  # kept alive, so that identity means the same kernel
        return same

    def saved_history(self) -> tuple[Array, Array, int]:
        """A copy of the predictor's history, for :meth:`restore_history`."""
        levels, steps, count, _ = self.history
        return levels.copy(), steps.copy(), int(count[0])

    def restore_history(self, saved: tuple[Array, Array, int]) -> None:
        levels, steps, count, _ = self.history
        levels[:], steps[:], count[0] = saved

    def subdivide(self, current: Array, leaf: Callable[[float, float], None], t_old: float, t_new: float,
                  max_subdivisions: int, failed: StepFailureError | None = None) -> None:
        """:func:`advance_subdivided` of the step ``t_old -> t_new`` (s) with ``leaf`` (which advances ``current``,
        the flat level, through :meth:`advance`), counted in :attr:`stats`. If it fails, ``current``, the
        predictor's history and the winch's constants are put back as they were before it (a half that
        converged before a later one failed changed them) and the :class:`StepFailureError` passed on."""
        saved = current.copy(), self.saved_history(), self.reel_snapshot()
        try:
            advance_subdivided(leaf, t_old, t_new, max_subdivisions, self.stats, failed)
        except StepFailureError:
            current[:] = saved[0]
            self.restore_history(saved[1])
            self.restore_reel(saved[2])
            raise

    def advance(self, current: Array, t_old: float, t_new: float, velocity: Array, wind: WindKernel,
                reel: ReelSegment | None = None) -> None:
        """One step of the flat level ``current`` (``[Y, X]``, changed in place) from ``t_old`` to ``t_new`` (s).

        ``velocity``: see :func:`_evaluate`. ``reel``: the winch's motion over the (outer) step that
        contains this one, or None (the length stays). Raises :class:`StepFailureError` (``current`` and
        the reel constants unchanged).
        """
        length, speed = reel.at(t_new) if reel is not None else (0.0, 0.0)
        converged, iterations, worst = advance_reeled(
            self.spec, self.work, self.history, current, float(t_old), float(t_new), velocity, wind,
            self.same_wind(wind), reel is not None, float(length), float(speed),
        )
        self.stats.newton_iterations += int(iterations)
        if not converged:
            raise StepFailureError(float(t_new), int(worst))


def advance_subdivided(leaf: Callable[[float, float], None], t_old: float, t_new: float, max_subdivisions: int,
                       stats: StepStats, failed: StepFailureError | None = None) -> None:
    """Take the step ``t_old -> t_new`` with ``leaf(a, b)``; on :class:`StepFailureError` halve it, recursively.

    A step may be halved ``max_subdivisions`` times deep before the failure is passed on; the caller
    restores its state then. ``failed``: the whole step was already tried and failed so (a caller's own
    compiled call of it, which changed nothing): go straight to its halves. The one subdivision routine
    of the tether alone and the coupled system.
    """

    def take(a: float, b: float, depth: int, failure: StepFailureError | None) -> None:
        try:
            if failure is not None:
                raise failure
            leaf(a, b)
        except StepFailureError:
            if depth >= max_subdivisions:
                raise
            stats.subdivisions += 1
            middle = 0.5 * (a + b)
            take(a, middle, depth + 1, None)
            take(middle, b, depth + 1, None)

    take(t_old, t_new, 0, failed)


__all__ = [
    "COUPLED_BANDS",
    "HULL_STATES",
    "TETHER_BANDS",
    "ReelSegment",
    "SolverSpec",
    "StepFailureError",
    "StepSolver",
    "StepStats",
    "StepWork",
    "advance_level",
    "advance_reeled",
    "advance_subdivided",
    "hold_length",
    "implicit_step",
    "predict_into",
    "reel_state",
    "reel_to",
    "set_reel_state",
]
