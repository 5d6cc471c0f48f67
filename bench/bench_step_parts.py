#!/usr/bin/env python3
"""Where a compiled coupled step's time goes: each part timed in a compiled loop, and the whole step.

Case: the coupled aerostat and tether in turbulence (17.5 m/s, sigma 0.9 m/s) after 50 steps from
trim, default 0.1 s step, ``--nodes`` nodes (51). Each part of the step (``tether_sim.step``) is
called ``--repeat`` times from a small compiled loop, so no Python call overhead is counted; the
whole step is timed through ``CoupledSystem.step()`` (one Python call per step) and through the
compiled multi-step loop the studies use (``CoupledSystem.run_recorded``). Results in
``bench/results_step_parts.json``. Compare parts within one run: the machine may be shared.

    python bench/bench_step_parts.py [--nodes 51] [--repeat 20000] [--out bench/results_step_parts.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numba
import numpy as np

import tether_sim.cable as cable
import tether_sim.step as step
from tether_sim.newton import box_lu, box_lu_solve
from tether_sim.params import load_params
from tether_sim.system import RECORD_COLUMNS, CoupledSystem


@numba.njit
def _evaluate(reps, spec, work, Y_old, X_old, velocity, wind):
    for _ in range(reps):
        step._evaluate(spec, work, work.level, Y_old, X_old, 5.1, 0.1, velocity, wind, work.residual)


@numba.njit
def _environment(reps, Y, c, atmosphere, wind, nodes):
    for _ in range(reps):
        cable.positions_into(Y, c[0], nodes[0], nodes[1])
        cable.environment_into(nodes[0], nodes[1], 5.1, wind, atmosphere, nodes[2], nodes[3], nodes[4])


@numba.njit
def _node_terms(reps, Y, c, nodes, terms):
    for _ in range(reps):
        cable.node_terms_into(Y, nodes[2], nodes[3], nodes[4], c, terms)


@numba.njit
def _jacobian(reps, spec, work, Y_old):
    for _ in range(reps):
        step._jacobian(spec, work, work.level, Y_old, 0.1)


@numba.njit
def _factor(reps, ab, pivots, factors):
    for _ in range(reps):
        box_lu(ab, 7, 7, step.HULL_STATES, pivots, factors)


@numba.njit
def _solve(reps, pivots, factors, b):
    for _ in range(reps):
        box_lu_solve(b.size, step.HULL_STATES, pivots, factors, b)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--nodes", type=int, default=51)
    parser.add_argument("--repeat", type=int, default=20000)
    parser.add_argument("--out", default=str(Path(__file__).with_name("results_step_parts.json")))
    args = parser.parse_args()
    params = load_params(overrides={"wind.speed": 17.5, "turbulence.sigma": 0.9, "tether.nodes": args.nodes})
    system = CoupledSystem.at_trim(params, kind="turbulence")
    for _ in range(50):
        system.step()
    solver = system.solver
    spec, wind = solver.spec, system.wind.kernel()
    work = solver.work
    z, R, ab, pivots, terms, nodes, factors = work.level, work.residual, work.jacobian, work.pivots, work.terms, \
        work.nodes, work.factors
    n_cable = 4 * args.nodes
    current = system.state_vector
    Y_old, X_old = current[:n_cable].reshape(-1, 4).copy(), current[n_cable:].copy()
    z[:] = current
    velocity = np.zeros(2)
    c, atmosphere = spec.cable, spec.atmosphere
    parts: dict[str, float] = {}

    def timed(name: str, loop, *loop_args) -> None:  # type: ignore[no-untyped-def]
        loop(1, *loop_args)
        start = time.perf_counter()
        loop(args.repeat, *loop_args)
        parts[name] = 1e6 * (time.perf_counter() - start) / args.repeat

    timed("residual (one evaluation)", _evaluate, spec, work, Y_old, X_old, velocity, wind)
    timed("  positions, wind and density at the nodes", _environment, Y_old, c, atmosphere, wind, nodes)
    timed("  node terms (tension law, weight, drag)", _node_terms, Y_old, c, nodes, terms)
    timed("Jacobian assembly", _jacobian, spec, work, Y_old)
    timed("block LU with partial pivoting (newton.box_lu)", _factor, ab, pivots, factors)
    timed("LU solve", _solve, pivots, factors, R.copy())
    n = 3000
    iterations = system.stats.newton_iterations
    start = time.perf_counter()
    for _ in range(n):
        system.step()
    parts["whole step, CoupledSystem.step() from Python"] = 1e6 * (time.perf_counter() - start) / n
    per_step_iterations = (system.stats.newton_iterations - iterations) / n
    rows = np.empty((2001, len(RECORD_COLUMNS)))
    system.run_recorded(system.time + params.sim.dt * np.arange(1, 3), rows)  # load (or compile) the loop first
    ends = system.time + params.sim.dt * np.arange(1, 2001)
    start = time.perf_counter()
    system.run_recorded(ends, rows, 0, 2000)
    parts["whole step, compiled loop (studies)"] = 1e6 * (time.perf_counter() - start) / 2000
    for name, value in parts.items():
        print(f"{name:48s} {value:8.2f} us")
    print(f"Newton iterations per step: {per_step_iterations:.2f}")
    record = {
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "machine": platform.platform(),
        "cpu_count": os.cpu_count(),
        "load_average": os.getloadavg(),
        "numba": numba.__version__,
        "nodes": args.nodes,
        "us": parts,
        "newton_iterations_per_step": per_step_iterations,
    }
    Path(args.out).write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
