#!/usr/bin/env python3
"""Side by side with MoorDyn: the heaving tether, wall time and top tension, 50 and 100 segments.

Recorded (``bench/results_moordyn.json``, one run of ``make bench-moordyn``, 3600 s simulated,
2026-12-15, 2-core Xeon shared with other engineers' test suites and sweeps, 1-minute load
average 5.2-5.5 throughout; diff = ours / MoorDyn - 1):

    segments | ours ms/s | MoorDyn ms/s | ratio | top tension mean (N)     | top tension std (N)
             |           |              |       | ours / MoorDyn / diff    | ours / MoorDyn / diff
    50       | 16.89     | 7.21 (*)     | 2.34  | 15545.7 / 15507.9 / +0.24 % | 2530.3 / 2527.2 / +0.12 %
    100      | 22.50     | 13.04 (*)    | 1.73  | 15542.9 / 15509.2 / +0.22 % | 2531.4 / 2526.3 / +0.20 %
    (t > 60 s: 50: +0.24 % / +0.12 %; 100: +0.22 % / +0.20 %; static top tension +0.24 % / +0.21 %)

(*) MoorDyn's two timings in that run were inflated by the other jobs: minutes later, at the same
load average, MoorDyn alone (the same set-up and loop) ran 3.4-3.9 ms per simulated s at 50
segments in every 300 s chunk of a 3600 s run and 8.8-9.2 ms at 100 (the throw-away check: 3.8 and
8.5; its cost does not grow with simulated time), while ours alone ran 15.5-15.7 ms per simulated s
(300 s runs, start-up included) at 50. With those, ours / MoorDyn is about 4.5-5 at 50 segments and
2.5 at 100: far from the aim (<= 0.2 and <= 0.1). The tensions meet the aim (3 %) with a margin:
the +0.24 % in the static tension and the mean is MoorDyn applying drag per unstretched length where
ours applies it per stretched length (ours has the factor 1 + eps, eps ~ 0.48 %): with MoorDyn's
Cd and CdAx scaled by 1.0047 its static top tension is 15360.7 N (50) and 15362.1 N (100) against
ours 15364.2 and 15361.4 N. With CdAx = 0.035 pi (the axial drag on pi^2 d) MoorDyn's mean drops
by a further 0.45 % (60 s check: static 15259 N, mean 15427 N, std 2531 N).

The case: the note's tether (every property read from ``config/kari_32m.yaml`` through
``tether_sim.params``) from the anchor at the origin to the top at (430, 880) m, fixed air density,
a uniform 20 m/s horizontal wind, the top heaving ``z = 880 + 2 sin(2 pi t / 10)`` m from t = 0,
3600 s simulated, 50 and 100 segments (ours: 51 and 101 nodes).

Ours runs as a whole process, start-up and static solve included::

    tether-sim cable --top 430 880 --wind 20 --heave 2 10 --duration 3600 --json \\
        --set atmosphere.model=fixed --set tether.nodes=51      # or 101

at the default step (``sim.dt``, 0.1 s). Its figures come from that one process: wall time, and
``tension_top`` (the cable tension at the top node, sampled every 0.01 s, linearly interpolated
between steps). The figures after the first 60 s are not in its output: they are the whole run's
sums less those of a second, untimed 60 s run, which takes exactly the same steps and samples.

MoorDyn (``moordyn`` from PyPI, pinned in ``requirements-bench.txt``; ``make bench-moordyn``) is set
up as its users set up a line in air (every choice is recorded in the JSON):

- The line lies wholly below MoorDyn's water surface (z = 0), shifted down by ``depth_shift`` m,
  its seabed 2000 m below the anchor: MoorDyn applies drag, current and buoyancy only below the
  surface. Fluid density is the air's (``rho``), ``g`` is ours, and a uniform steady current
  (``Currents 1``, ``current_profile.txt``) of 20 m/s along x is the wind.
- Line type: ``Diam`` d, ``EA`` = E pi d^2 / 4, ``BA`` 5000 N s (internal damping: MoorDyn's
  tension is ``EA strain + BA strain_rate``; ours has no damping term), ``EI`` 0, ``Cd`` = C_Dn on
  the diameter, ``Ca`` 1, ``CaAx`` 0. ``CdAx``: MoorDyn's tangential drag is
  ``1/2 rho_w d pi CdAx |v_q| v_q`` per unstretched length (``source/Line.cpp``:
  ``Dq = vq_mag * Cdt * pi * 0.5 * rho_w * d * l``; docs/inputs.rst: "CdAx - tangential drag
  coefficient (with respect to surface area, pi*d*l)"): it is already on the perimeter, like our
  C_Dt, so CdAx = C_Dt = 0.035 (not 0.035 pi, which would triple the axial drag).
- Weight: MoorDyn's weight per length is ``(MassDen - rho_w pi d^2/4) g``. ``MassDen`` is set to
  ``m + rho_air pi d^2 / 4`` (0.30024 kg/m) so that the net weight is ours, ``m g``.
- Time integrator ``RK2`` (MoorDyn's explicit midpoint rule) at ``dtM`` = 0.9 of its stability
  limit. The limit is that of the highest axial mode of the lumped-mass chain (adjacent nodes out of
  phase; MoorDyn's docs/troubleshooting.rst): with dl = L / N, the transit time of an axial wave
  over one segment ``tau = dl / sqrt(EA / m)``, ``omega_n = 2 / tau`` and the segment damping ratio
  ``zeta = BA / (dl sqrt(EA m))``, the mode's eigenvalue is ``omega_n (-zeta + i sqrt(1 - zeta^2))``
  and RK2's amplification ``|1 + z + z^2 / 2|`` stays <= 1 up to ``z = s`` with
  ``s^3 - 4 zeta s^2 + 8 zeta^2 s - 8 zeta = 0``:

      dt_crit = s(zeta) tau / 2       (undamped, zeta -> 0: s -> (8 zeta)^(1/3) -> 0)

  which gives 4.67 ms at 50 segments (zeta 0.26) and 3.04 ms at 100 (zeta 0.52); measured with
  MoorDyn on this case: 4.7 ms stable, 4.8 ms unstable at 50 segments. ``dtM`` = 4.20 and 2.74 ms.
  MoorDyn splits each 0.01 s coupling interval into steps of dtM and a shorter remainder (3 and 4
  steps per interval).
- Coupled from Python every 0.01 s: the top is a ``Coupled`` point; ``moordyn.Step(system, x, v,
  t, 0.01)`` moves it as ``x + v (t' - t)`` within the interval, with x the prescribed position at
  t and v the secant velocity to the next one, so it lands on every prescribed position exactly.
- Initial condition, not timed: ``moordyn.Init`` (catenary and stationary solve; moordyn 2.7.2
  applies no current during it), then a wind relaxation with the top held at its mean position
  until the top force changes by less than 1e-7 over 10 s (MoorDyn's static top tension is recorded
  beside ours). The heave then starts at t = 0 from rest, as ours does. Timed: from there to the
  end of the run (every ``Step``, the prescribed motion, the sampling).
- Top tension: the magnitude of the force the line exerts on the coupled top point, as ``Step``
  returns it: the top segment's tension (with its damping) plus the weight and drag of the top
  half segment, i.e. the lumped model's tension at the top node (the top segment's own tension,
  ``GetLineFairTen``, is its value half a segment lower, 27 N less at 50 segments). MoorDyn's
  forces after a ``Step`` are those of the last RHS evaluation, the midpoint stage of the last
  substep, so each sample is dated half that substep before the interval's end and the series is
  linearly interpolated onto the same 0.01 s grid as ours.

Relative differences are ``ours / MoorDyn - 1``; the wall-time ratio is ours / MoorDyn.

    python bench/bench_moordyn.py [--duration 3600] [--segments 50 100] [--skip-ours] [--skip-moordyn]
                                  [--out bench/results_moordyn.json]

"""

from __future__ import annotations

import argparse
import contextlib
import importlib.metadata
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from tether_sim.params import Params, load_params
from tether_sim.scenarios import SAMPLE_INTERVAL_S

REPO = Path(__file__).resolve().parent.parent

# The case (the brief's numbers; everything about the tether comes from the parameter file)
TOP = (430.0, 880.0)  # m, x downwind and z up from the anchor
WIND = 20.0  # m/s, uniform, horizontal
HEAVE_AMPLITUDE = 2.0  # m
HEAVE_PERIOD = 10.0  # s
AFTER_S = 60.0  # statistics are also given for t > AFTER_S, for information

# MoorDyn's set-up
COUPLING_DT = 0.01  # s, MoorDyn is stepped (and sampled) this often from Python
BA = 5000.0  # N s, MoorDyn's internal (axial) damping
CA_NORMAL = 1.0
CA_AXIAL = 0.0
DT_FRACTION = 0.9  # dtM as a fraction of RK2's stability limit
SEABED_BELOW_ANCHOR = 2000.0  # m
RELAX_CHUNK_S = 10.0  # wind relaxation: the top force is checked every this many seconds ...
RELAX_TOLERANCE = 1e-7  # ... until its relative change over a chunk is below this
RELAX_MAX_S = 1200.0


def our_overrides(segments: int) -> dict[str, object]:
    return {"tether.nodes": segments + 1, "atmosphere.model": "fixed"}


# --------------------------------------------------------------------------------------------
# Ours: the command line as a process
# --------------------------------------------------------------------------------------------


def our_command(segments: int, duration: float) -> list[str]:
    entry = Path(sys.executable).with_name("tether-sim")
    head = [str(entry)] if entry.exists() else [sys.executable, "-m", "tether_sim.cli"]
    sets = [item for key, value in our_overrides(segments).items() for item in ("--set", f"{key}={value}")]
    return [
        *head, "cable", "--top", str(TOP[0]), str(TOP[1]), "--wind", str(WIND),
        "--heave", str(HEAVE_AMPLITUDE), str(HEAVE_PERIOD), "--duration", str(duration), "--json", *sets,
    ]  # fmt: skip


def run_ours_process(segments: int, duration: float) -> tuple[dict, float]:
    command = our_command(segments, duration)
    start = time.perf_counter()
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} exited {done.returncode}: {done.stderr.strip()}")
    return json.loads(done.stdout), wall


def samples_of(duration: float) -> int:
    """Number of tension samples in a run of ``duration`` s (as ``run_prescribed_motion``)."""
    return math.floor(duration / SAMPLE_INTERVAL_S + 1e-9) + 1


def stats_after(whole: dict, head: dict, n_whole: int, n_head: int) -> dict[str, float]:
    """Mean and std of the samples of ``whole`` that are not in ``head`` (its first ``n_head``)."""
    total = whole["mean"] * n_whole - head["mean"] * n_head
    squares = n_whole * (whole["std"] ** 2 + whole["mean"] ** 2) - n_head * (head["std"] ** 2 + head["mean"] ** 2)
    n = n_whole - n_head
    mean = total / n
    return {"mean": mean, "std": math.sqrt(max(squares / n - mean**2, 0.0))}


def run_ours(segments: int, duration: float) -> dict:
    # Untimed first: a 1 s run compiles into numba's on-disk cache if the sources changed since the
    # last run (a one-off cost, stated apart in docs/performance.md), so the timed process starts warm, as
    # every run after a machine's first does.
    run_ours_process(segments, 1.0)
    out, wall = run_ours_process(segments, duration)
    result = {
        "command": " ".join(our_command(segments, duration)),
        "nodes": out["nodes"],
        "dt_s": out["dt_s"],
        "steps": out["steps"],
        "newton_iterations": out["newton_iterations"],
        "wall_s": wall,
        "wall_ms_per_simulated_s": 1e3 * wall / duration,
        "tension_top_static_N": out["tension_top_N"],
        "tension_top": out["tension_top"],
        "top_position_error_max_m": out["top_position_error_max_m"],
    }
    if duration > AFTER_S:  # untimed: the first AFTER_S seconds alone, to take them out of the sums
        head, _ = run_ours_process(segments, AFTER_S)
        result["tension_top_after"] = stats_after(
            out["tension_top"], head["tension_top"], samples_of(duration), samples_of(AFTER_S)
        )
    return result


# --------------------------------------------------------------------------------------------
# MoorDyn
# --------------------------------------------------------------------------------------------


def rk2_stability_limit(length: float, segments: int, axial_stiffness: float, mass: float, ba: float) -> dict:
    """RK2's step limit on the highest axial mode of the lumped-mass chain (see the docstring)."""
    dl = length / segments
    tau = dl / math.sqrt(axial_stiffness / mass)
    zeta = ba / (dl * math.sqrt(axial_stiffness * mass))
    if not 0.0 < zeta < 1.0:
        raise ValueError(f"segment damping ratio {zeta}: the formula assumes an underdamped mode")
    roots = np.roots([1.0, -4.0 * zeta, 8.0 * zeta**2, -8.0 * zeta])
    s = float(min(r.real for r in roots if abs(r.imag) < 1e-9 and r.real > 0.0))
    return {
        "segment_length_m": dl,
        "axial_transit_time_s": tau,
        "segment_damping_ratio": zeta,
        "dt_crit_s": 0.5 * s * tau,
    }


def moordyn_setup(params: Params, segments: int) -> dict:
    """Every MoorDyn input, derived from our parameters (recorded in the JSON)."""
    tether = params.tether
    d = tether.diameter
    area = math.pi * d**2 / 4.0
    rho = params.atmosphere.density
    reference = {"perimeter": math.pi * d, "diameter": d}
    # MoorDyn: normal drag on d, axial drag on pi d (Line.cpp, docs/inputs.rst)
    cd = tether.drag_normal * reference[tether.drag_normal_reference] / d
    cd_axial = tether.drag_tangential * reference[tether.drag_tangential_reference] / (math.pi * d)
    mass_density = tether.mass_per_length + rho * area  # net weight (MassDen - rho A) g = m g
    ea = tether.elastic_modulus * area
    limit = rk2_stability_limit(tether.length, segments, ea, mass_density, BA)
    dtm = float(DT_FRACTION * limit["dt_crit_s"])
    full = math.floor(COUPLING_DT / dtm + 1e-9)
    remainder = COUPLING_DT - full * dtm
    last = remainder if remainder > 1e-12 else dtm
    depth_shift = 100.0 * math.ceil((TOP[1] + HEAVE_AMPLITUDE + 100.0) / 100.0)
    return {
        "segments": segments,
        "diameter_m": d,
        "mass_density_kg_per_m": mass_density,
        "EA_N": ea,
        "BA_Ns": BA,
        "Cd": cd,
        "Ca": CA_NORMAL,
        "CdAx": cd_axial,
        "CaAx": CA_AXIAL,
        "unstretched_length_m": tether.length,
        "fluid_density_kg_per_m3": rho,
        "gravity_m_per_s2": params.environment.gravity,
        "current_m_per_s": WIND,
        "depth_shift_m": depth_shift,
        "water_depth_m": depth_shift + SEABED_BELOW_ANCHOR,
        "time_scheme": "RK2",
        "rk2_limit": limit,
        "dtM_s": dtm,
        "dtM_fraction_of_limit": DT_FRACTION,
        "coupling_dt_s": COUPLING_DT,
        "substeps_per_coupling": full + (1 if remainder > 1e-12 else 0),
        "last_substep_s": last,
    }


def moordyn_input(setup: dict) -> str:
    columns = ("diameter_m", "mass_density_kg_per_m", "EA_N", "BA_Ns", None, "Cd", "Ca", "CdAx", "CaAx")
    line_type = "  ".join("0.0" if key is None else repr(setup[key]) for key in columns)  # None: EI
    z_anchor = -setup["depth_shift_m"]
    z_top = TOP[1] - setup["depth_shift_m"]
    return f"""--------------------- MoorDyn Input File ------------------------------------
tether_sim benchmark: the KARI tether in air (bench/bench_moordyn.py)
----------------------- LINE TYPES ------------------------------------------
TypeName   Diam    Mass/m     EA     BA/-zeta   EI   Cd     Ca     CdAx    CaAx
(name)     (m)     (kg/m)     (N)    (N-s/-)    (N-m^2)  (-)   (-)  (-)   (-)
tether  {line_type}
---------------------- POINT PROPERTIES --------------------------------
ID    Type      X       Y       Z       Mass   Volume  CdA    Ca
(#)   (-)       (m)     (m)     (m)     (kg)   (m^3)   (m^2)  (-)
1     Fixed     0.0     0.0     {z_anchor!r}     0      0       0      0
2     Coupled   {TOP[0]!r}   0.0     {z_top!r}     0      0       0      0
---------------------- LINES ----------------------------------------
ID   LineType   AttachA  AttachB  UnstrLen  NumSegs  LineOutputs
(#)   (name)     (#)      (#)       (m)       (-)     (-)
1     tether     1        2         {setup["unstretched_length_m"]!r}   {setup["segments"]}   -
---------------------- OPTIONS -----------------------------------------
0                      writeLog
RK2                    tScheme
{setup["dtM_s"]!r}     dtM
{setup["gravity_m_per_s2"]!r}  g
{setup["fluid_density_kg_per_m3"]!r}  rho
{setup["water_depth_m"]!r}  WtrDpth
1                      Currents
1                      disableOutput
1                      disableOutTime
------------------------- need this line --------------------------------------
"""


def current_profile(setup: dict) -> str:
    u = setup["current_m_per_s"]
    return (
        "--------------------- MoorDyn steady currents File ----------------------------------\n"
        "the wind, uniform, as a current\n"
        "z (m), ux (m/s), uy (m/s), uz (m/s)\n"
        f"{-setup['water_depth_m']!r} {u!r} 0.0 0.0\n"
        f"0.0 {u!r} 0.0 0.0\n"
    )


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """MoorDyn's C++ code prints a banner and its set-up to the process's stdout: send it away."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def norm3(f) -> float:
    return math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])


def run_moordyn(params: Params, segments: int, duration: float) -> dict:
    import moordyn

    setup = moordyn_setup(params, segments)
    x_top = TOP[0]
    z_top = TOP[1] - setup["depth_shift_m"]
    omega = 2.0 * math.pi / HEAVE_PERIOD
    with tempfile.TemporaryDirectory(prefix="bench_moordyn_") as folder:
        path = Path(folder) / "tether.txt"
        path.write_text(moordyn_input(setup))
        (Path(folder) / "current_profile.txt").write_text(current_profile(setup))
        with quiet_stdout():
            system = moordyn.Create(str(path))
            start = time.perf_counter()
            moordyn.Init(system, [x_top, 0.0, z_top], [0.0, 0.0, 0.0])
            init_wall = time.perf_counter() - start
            # wind relaxation with the top held (untimed)
            t = 0.0
            chunk = round(RELAX_CHUNK_S / COUPLING_DT)
            previous = None
            start = time.perf_counter()
            while True:
                for _ in range(chunk):
                    f = moordyn.Step(system, [x_top, 0.0, z_top], [0.0, 0.0, 0.0], t, COUPLING_DT)
                    t += COUPLING_DT
                tension = norm3(f)
                if previous is not None and abs(tension - previous) < RELAX_TOLERANCE * tension:
                    break
                if t >= RELAX_MAX_S:
                    raise RuntimeError(f"MoorDyn's wind relaxation did not settle in {RELAX_MAX_S} s")
                previous = tension
            relax_wall = time.perf_counter() - start
            relax_time = t
            static_tension = tension

            # the timed run: heave from t = 0 (MoorDyn's clock reads relax_time + t)
            n = round(duration / COUPLING_DT)
            z = [z_top + HEAVE_AMPLITUDE * math.sin(omega * k * COUPLING_DT) for k in range(n + 1)]
            tensions = [static_tension] + [0.0] * n
            step = moordyn.Step
            start = time.perf_counter()
            for k in range(n):
                zk = z[k]
                f = step(
                    system,
                    [x_top, 0.0, zk],
                    [0.0, 0.0, (z[k + 1] - zk) / COUPLING_DT],
                    relax_time + k * COUPLING_DT,
                    COUPLING_DT,
                )
                tensions[k + 1] = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
            wall = time.perf_counter() - start
            moordyn.Close(system)
    series = np.asarray(tensions)
    if not np.all(np.isfinite(series)):
        raise RuntimeError("MoorDyn's top tension is not finite: unstable time step?")
    # sample k >= 1 belongs to the midpoint stage of the interval's last substep
    times = np.arange(n + 1) * COUPLING_DT
    times[1:] -= 0.5 * setup["last_substep_s"]
    grid = np.arange(samples_of(duration)) * SAMPLE_INTERVAL_S
    sampled = np.interp(grid, times, series)
    after = sampled[grid > AFTER_S + 1e-9]
    result = {
        "setup": setup,
        "init_wall_s": init_wall,
        "relaxation_simulated_s": relax_time,
        "relaxation_wall_s": relax_wall,
        "wall_s": wall,
        "wall_ms_per_simulated_s": 1e3 * wall / duration,
        "tension_top_static_N": static_tension,
        "tension_top": {
            "mean": float(sampled.mean()),
            "std": float(sampled.std()),
            "min": float(sampled.min()),
            "max": float(sampled.max()),
        },
    }
    if after.size:
        result["tension_top_after"] = {"mean": float(after.mean()), "std": float(after.std())}
    return result


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------


def machine() -> dict:
    cpu = "unknown"
    with contextlib.suppress(OSError), open("/proc/cpuinfo") as info:
        cpu = next((line.split(":", 1)[1].strip() for line in info if line.startswith("model name")), cpu)
    uname = subprocess.run(["uname", "-a"], capture_output=True, text=True, check=False).stdout.strip()
    versions = {"python": platform.python_version(), "numpy": np.__version__}
    with contextlib.suppress(importlib.metadata.PackageNotFoundError):
        versions["moordyn"] = importlib.metadata.version("moordyn")
    return {"uname": uname or platform.platform(), "cpu": cpu, "cores": os.cpu_count(), **versions}


def compare(ours: dict | None, theirs: dict | None, duration: float) -> dict:
    row: dict[str, object] = {}
    if ours and theirs:
        row["wall_ratio_ours_over_moordyn"] = ours["wall_ms_per_simulated_s"] / theirs["wall_ms_per_simulated_s"]
        row["static_tension_top_rel_diff"] = ours["tension_top_static_N"] / theirs["tension_top_static_N"] - 1.0
        for key in ("tension_top", "tension_top_after"):
            if key in ours and key in theirs:
                row[f"{key}_rel_diff"] = {q: ours[key][q] / theirs[key][q] - 1.0 for q in ("mean", "std")}
    return row


def print_table(results: list[dict], duration: float) -> None:
    print(
        f"Heaving tether, {duration:g} s simulated: "
        "ours (tether-sim cable, process) against MoorDyn (RK2, coupled every 0.01 s)"
    )
    print(f"{'segments':>8} | {'ours ms/s':>9} {'MoorDyn ms/s':>12} {'ratio':>6} | "
          f"{'ours mean':>10} {'MD mean':>10} {'diff':>7} | {'ours std':>9} {'MD std':>9} {'diff':>7}")  # fmt: skip
    for key, label in (("tension_top", "whole run"), ("tension_top_after", f"t > {AFTER_S:g} s")):
        for r in results:
            ours, theirs, cmp = r.get("ours"), r.get("moordyn"), r["comparison"]
            if (ours and key not in ours) or (theirs and key not in theirs):
                continue

            def cell(source, field, width, fmt):
                return f"{format(source[field], fmt):>{width}}" if source else f"{'-':>{width}}"

            ratio = (
                f"{cmp['wall_ratio_ours_over_moordyn']:6.2f}" if "wall_ratio_ours_over_moordyn" in cmp else f"{'-':>6}"
            )
            diff = cmp.get(f"{key}_rel_diff")
            d_mean = f"{100 * diff['mean']:+6.2f}%" if diff else f"{'-':>7}"
            d_std = f"{100 * diff['std']:+6.2f}%" if diff else f"{'-':>7}"
            ours_t, theirs_t = (ours or {}).get(key), (theirs or {}).get(key)
            print(
                f"{r['segments']:>8} | {cell(ours, 'wall_ms_per_simulated_s', 9, '.2f')} "
                f"{cell(theirs, 'wall_ms_per_simulated_s', 12, '.2f')} {ratio} | "
                f"{cell(ours_t, 'mean', 10, '.1f')} {cell(theirs_t, 'mean', 10, '.1f')} {d_mean} | "
                f"{cell(ours_t, 'std', 9, '.1f')} {cell(theirs_t, 'std', 9, '.1f')} {d_std}   ({label})"
            )
    for r in results:
        ours, theirs = r.get("ours"), r.get("moordyn")
        if theirs:
            s = theirs["setup"]
            print(
                f"  {r['segments']} segments: MoorDyn dtM {1e3 * s['dtM_s']:.2f} ms "
                f"= {s['dtM_fraction_of_limit']} x RK2 limit "
                f"{1e3 * s['rk2_limit']['dt_crit_s']:.2f} ms ({s['substeps_per_coupling']} substeps per 0.01 s), "
                f"wind relaxation {theirs['relaxation_simulated_s']:g} s; static top tension MoorDyn "
                f"{theirs['tension_top_static_N']:.1f} N"
                + (f", ours {ours['tension_top_static_N']:.1f} N" if ours else "")
            )
    print("  diff = ours / MoorDyn - 1; ratio = ours / MoorDyn wall time (ours: whole process incl. start-up)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=3600.0, help="simulated seconds (default 3600)")
    parser.add_argument("--segments", type=int, nargs="+", default=[50, 100], help="segment counts (default 50 100)")
    parser.add_argument("--skip-ours", action="store_true", help="do not run tether-sim")
    parser.add_argument("--skip-moordyn", action="store_true", help="do not run MoorDyn")
    parser.add_argument("--out", type=Path, help="write the results as JSON here (e.g. bench/results_moordyn.json)")
    parser.add_argument("--note", default="", help="free text stored in the JSON (e.g. the machine's load)")
    args = parser.parse_args()
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        parser.error(f"--duration {args.duration}: expected a positive number of seconds")
    if any(n < 2 for n in args.segments):
        parser.error("--segments: at least 2 each")

    load_before = os.getloadavg()
    results = []
    for segments in args.segments:
        params = load_params(overrides=our_overrides(segments))
        row: dict[str, object] = {"segments": segments}
        if not args.skip_moordyn:
            load = os.getloadavg()[0]
            row["moordyn"] = run_moordyn(params, segments, args.duration)
            row["moordyn"]["load_average_1min_before_after"] = [load, os.getloadavg()[0]]
        if not args.skip_ours:
            load = os.getloadavg()[0]
            row["ours"] = run_ours(segments, args.duration)
            row["ours"]["load_average_1min_before_after"] = [load, os.getloadavg()[0]]
        row["comparison"] = compare(row.get("ours"), row.get("moordyn"), args.duration)
        results.append(row)
    print_table(results, args.duration)

    if args.out:
        params = load_params(overrides=our_overrides(args.segments[0]))
        t = params.tether
        record = {
            "date": time.strftime("%Y-%m-%d %H:%M:%S %z"),
            "machine": machine(),
            "shared_machine": "2 cores shared with other engineers' jobs: timings are noisy (noise only adds time)",
            "load_average_1_5_15_min": {"before": list(load_before), "after": list(os.getloadavg())},
            "note": args.note,
            "case": {
                "config": "config/kari_32m.yaml",
                "tether": {
                    "length_m": t.length,
                    "diameter_m": t.diameter,
                    "mass_per_length_kg_per_m": t.mass_per_length,
                    "elastic_modulus_Pa": t.elastic_modulus,
                    "drag_normal": t.drag_normal,
                    "drag_normal_reference": t.drag_normal_reference,
                    "drag_tangential": t.drag_tangential,
                    "drag_tangential_reference": t.drag_tangential_reference,
                },
                "air_density_kg_per_m3": params.atmosphere.density,
                "gravity_m_per_s2": params.environment.gravity,
                "anchor_m": [0.0, 0.0],
                "top_m": list(TOP),
                "wind_m_per_s": WIND,
                "heave": {"amplitude_m": HEAVE_AMPLITUDE, "period_s": HEAVE_PERIOD},
                "duration_s": args.duration,
                "sample_interval_s": SAMPLE_INTERVAL_S,
                "statistics_after_s": AFTER_S,
            },
            "definitions": {
                "rel_diff": "ours / MoorDyn - 1",
                "wall_ratio_ours_over_moordyn": "ours' whole process (start-up, static solve, run) per simulated s "
                "over "
                "MoorDyn's run after Init and the wind relaxation, per simulated s",
                "moordyn_top_tension": "|force of the line on the coupled top point| as Step returns it (top segment "
                "tension incl. BA damping + the top half segment's weight and drag), dated at the midpoint stage of "
                "the last substep, interpolated onto the 0.01 s grid",
                "ours_tension_top_after": "whole-run sums less those of an untimed run of the first 60 s alone",
            },
            "results": results,
        }
        args.out.write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
