"""Newton-Raphson for the implicit steps, on banded systems, with a backtracking line search.

One solver serves the tether alone (:class:`tether_sim.cable.Tether`) and the coupled hull and
tether (:class:`tether_sim.system.CoupledSystem`): they differ only in their residual, Jacobian and
bandwidths.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_banded

Array = NDArray[np.float64]


class NewtonConvergenceError(RuntimeError):
    """Newton did not converge; ``index`` is the unknown/row with the largest scaled residual."""

    def __init__(self, index: int) -> None:
        super().__init__(f"Newton iteration did not converge (worst row {index})")
        self.index = index


@dataclass(frozen=True)
class NewtonSettings:
    """Tolerance on the scaled update and scaled residual, and the iteration budget."""

    tolerance: float
    max_iterations: int
    line_search_halvings: int = 12


def newton_solve(
    evaluate: Callable[[Array], tuple[Array, Any]],
    jacobian: Callable[[Array, Any], Array],
    x0: Array,
    residual_scale: Array,
    update_scale: Array,
    bands: tuple[int, int],
    settings: NewtonSettings,
) -> tuple[Array, int]:
    """Solve ``R(x) = 0``; returns the solution and the number of Newton iterations taken.

    ``evaluate(x) -> (R, context)`` gives the unscaled residual and whatever the Jacobian can reuse;
    ``jacobian(x, context)`` returns the Jacobian in LAPACK banded storage for ``bands``. The
    iteration stops when the last full update, scaled by ``update_scale``, and the residual *at the
    returned state*, scaled by ``residual_scale``, are both at most ``settings.tolerance``. A
    backtracking line search halves the step until the scaled residual norm decreases (a full
    Newton step can jump back and forth across a sharp knee of the tension law for ever).
    Raises :class:`NewtonConvergenceError` (never returns a non-finite state).
    """
    tol = settings.tolerance
    x = np.array(x0, dtype=float)
    R, context = evaluate(x)
    R_scaled = R * residual_scale
    worst = int(np.argmax(np.abs(R_scaled))) if np.all(np.isfinite(R_scaled)) else 0
    iterations = 0
    for _ in range(settings.max_iterations):
        if not np.all(np.isfinite(R_scaled)):
            worst = int(np.flatnonzero(~np.isfinite(R_scaled))[0])
            break
        ab = jacobian(x, context)
        if not np.all(np.isfinite(ab)):
            break
        try:
            update = solve_banded(bands, ab, -R, overwrite_ab=True, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            break
        iterations += 1
        if not np.all(np.isfinite(update)):
            break
        norm = float(np.dot(R_scaled, R_scaled))
        scaled_update = float(np.max(np.abs(update) * update_scale))
        step = 1.0
        for _ in range(settings.line_search_halvings):
            trial = x + step * update
            R_trial, context_trial = evaluate(trial)
            R_trial_scaled = R_trial * residual_scale
            if np.all(np.isfinite(R_trial_scaled)) and (
                np.max(np.abs(R_trial_scaled)) <= tol
                or float(np.dot(R_trial_scaled, R_trial_scaled)) < (1.0 - 1e-4 * step) * norm
            ):
                break
            step *= 0.5
        x, R, R_scaled, context = trial, R_trial, R_trial_scaled, context_trial
        if np.all(np.isfinite(R_scaled)):
            worst = int(np.argmax(np.abs(R_scaled)))
        if step == 1.0 and scaled_update <= tol and np.max(np.abs(R_scaled)) <= tol:
            return x, iterations
    raise NewtonConvergenceError(worst)
