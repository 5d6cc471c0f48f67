"""`tether-sim sweep`: the spec's validation, the output files, failed runs as rows; the same sweep
on a Dask distributed cluster (a LocalCluster of 2 worker processes shared by the module): the local
pool's results bit for bit, no run lost when a worker is killed mid-sweep, bad addresses in one
line; the progress bar; the core without the optional dask extra. Runs are short (10 s) and few:
most of their cost is the trim."""

from __future__ import annotations

import csv
import json
import logging
import math
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import pytest
from conftest import require_extra

from tether_sim import parallel
from tether_sim.cli import main
from tether_sim.params import load_params
from tether_sim.sweep import SweepCondition, load_spec, run_sweep, write_rows

T = TypeVar("T")

# two conditions x short runs: one that flies, one whose solver is starved so every run fails at
# the first step (a physics failure that must come back as a row)
SMALL_SPEC = """\
defaults: {duration: 10, seed_base: 5, seeds: 2}
conditions:
  - {wind: 17.5, sigma: 0.9}
  - {name: starved, wind: 17.5, sigma: 0.9, seeds: 1, sim.newton_max_iterations: 1, sim.max_subdivisions: 0}
"""


def _spec(tmp_path: Path, text: str, name: str = "spec.yaml") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def _read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as stream:
        return list(csv.DictReader(stream))


@pytest.fixture(scope="module")
def spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("spec") / "spec.yaml"
    path.write_text(SMALL_SPEC, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def pool_sweep(spec: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """The reference: ``tether-sim sweep --jobs 2`` (the local process pool); its output directory
    and the JSON it printed."""
    out = tmp_path_factory.mktemp("pool") / "out"
    stdout = subprocess.run([sys.executable, "-m", "tether_sim.cli", "sweep", "--spec", str(spec), "--out", str(out),
                             "--jobs", "2", "--json"], capture_output=True, text=True, timeout=300, check=True).stdout
    return out, json.loads(stdout)


def test_sweep_writes_runs_conditions_and_the_design_load(pool_sweep: tuple[Path, dict[str, Any]]) -> None:
    out, printed = pool_sweep
    runs = _read_csv(out / "runs.csv")
    # every run is a row, in spec then seed order; failed runs carry their error, never a gap
    assert [(r["condition"], r["seed"]) for r in runs] == [("U17.5_s0.9", "5"), ("U17.5_s0.9", "6"), ("starved", "5")]
    for row in runs[:2]:
        assert row["error"] == ""
        t_min, t_mean, t_max = (float(row[f"tension_top_{k}_N"]) for k in ("min", "mean", "max"))
        assert t_min < t_mean < t_max and float(row["tension_top_std_N"]) > 0.0
        assert float(row["tension_ground_max_N"]) < t_max  # the tether's weight and drag
        assert float(row["pitch_min_deg"]) < float(row["pitch_max_deg"])
        assert 0.0 < float(row["tether_clearance_min_m"]) < float(row["hull_altitude_min_m"])
        assert row["below_anchor_steps"] == "0" and row["sim.newton_max_iterations"] == "10"
    assert runs[2]["error"].startswith("CoupledSolverError: coupled Newton iteration did not converge")
    # a failed run keeps what it reached: here only the trimmed level (the first step failed), so its extremes are
    # the trim's; it says what ended it and the command that runs it again
    starved_run = runs[2]
    assert starved_run["sim.newton_max_iterations"] == "1" and starved_run["event"] == "solver_failure"
    assert float(starved_run["tension_top_max_N"]) == float(starved_run["tension_top_min_N"]) \
        == pytest.approx(float(starved_run["tension_top_trim_N"]), rel=1e-12)
    assert float(starved_run["ended_at_s"]) == 0.0
    assert starved_run["reproduce"].startswith("tether-sim turbulence --out OUT ")
    assert "--set sim.newton_max_iterations=1" in starved_run["reproduce"]
    assert "--set turbulence.seed=5" in starved_run["reproduce"]
    conditions = _read_csv(out / "conditions.csv")
    assert [c["condition"] for c in conditions] == ["U17.5_s0.9", "starved"]
    flying, starved = conditions
    maxima = [float(r["tension_top_max_N"]) for r in runs[:2]]
    assert flying["runs_ok"] == "2" and float(flying["tension_top_max_N_largest"]) == max(maxima)
    mpm, p90 = float(flying["design_tension_mpm_N"]), float(flying["design_tension_p90_N"])
    scale = float(flying["gumbel_scale_N"])
    assert p90 == pytest.approx(mpm - scale * math.log(-math.log(0.9)), rel=1e-12) and scale > 0.0
    assert starved["runs_ok"] == "0" and starved["runs_failed"] == "1"
    assert starved["design_tension_mpm_N"] == "" and "no Gumbel fit" in starved["fit_note"]
    assert "seed 5: CoupledSolverError" in starved["errors"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 3 and summary["failed"] == 1 and len(summary["per_condition"]) == 2
    assert summary == {**printed, "per_condition": summary["per_condition"]}
    assert (out / "design_load.png").stat().st_size > 10_000


def test_csv_spec_reads_like_the_yaml(tmp_path: Path) -> None:
    base = load_params()
    yaml_conditions = load_spec(_spec(tmp_path, SMALL_SPEC), base)
    csv_text = ("# comment\nname,wind,sigma,duration,seed_base,seeds,sim.newton_max_iterations,sim.max_subdivisions\n"
                ",17.5,0.9,10,5,2,,\nstarved,17.5,0.9,10,5,1,1,0\n")
    csv_conditions = load_spec(_spec(tmp_path, csv_text, "spec.csv"), base)
    assert yaml_conditions == csv_conditions
    shipped = Path(__file__).resolve().parent.parent / "docs" / "examples"
    assert load_spec(shipped / "sweep_example.yaml", base) == load_spec(shipped / "sweep_example.csv", base)


@pytest.mark.parametrize(
    ("text", "name", "fragment"),
    [
        ("conditions:\n  - {windd: 17.5}\n", "spec.yaml",
         "condition 1: unknown key 'windd'; allowed: name, wind, sigma, duration, seed_base, seeds, study, "
         "winch_profile, or a parameter"),
        ("conditions:\n  - {wind: 17.5, sigma: -1}\n", "spec.yaml",
         "condition 1: sigma: turbulence.sigma = -1.0: expected a number in [0, 20]"),
        ("conditions:\n  - {wind: 17.5, sigma: 0}\n", "spec.yaml", "sigma = 0: expected a gust intensity in (0, 20]"),
        ("conditions:\n  - {sigma: 1}\n  - {wind: 500, sigma: 1}\n", "spec.yaml",
         "condition 2: wind: wind.speed = 500.0: expected a number in [0, 80]"),
        ("defaults: {duration: 0}\nconditions:\n  - {sigma: 1}\n", "spec.yaml",
         "duration: turbulence.duration = 0.0: expected a number in (0, 1e+06]"),
        ("conditions:\n  - {sigma: 1, seeds: 0}\n", "spec.yaml", "seeds = 0: expected an integer in [1, 10000]"),
        ("conditions:\n  - {sigma: 1, seeds: 2.5}\n", "spec.yaml", "seeds = 2.5: expected an integer in [1, 10000]"),
        ("conditions:\n  - {sigma: 1, seed_base: -1}\n", "spec.yaml",
         "seed_base: turbulence.seed = -1: expected an integer in [0,"),
        ("conditions:\n  - {sigma: 1, tether.nodez: 20}\n", "spec.yaml", "tether.nodez: unknown parameter"),
        ("conditions:\n  - {sigma: 1, tether.nodes: 2}\n", "spec.yaml",
         "tether.nodes = 2: expected an integer in [3, 100000]"),
        ("conditions:\n  - {sigma: 1, sim.below_anchor: maybe}\n", "spec.yaml",
         "expected one of 'contact', 'fail', 'warn'"),
        ("conditions:\n  - {sigma: 1, wind: 10, wind.speed: 12}\n", "spec.yaml", "wind.speed given twice"),
        ("conditions:\n  - {name: a, sigma: 1}\n  - {name: a, sigma: 2}\n", "spec.yaml",
         "condition 2: name 'a' is used by another condition"),
        ("condition:\n  - {sigma: 1}\n", "spec.yaml",
         "unknown top-level key 'condition'; allowed: defaults, conditions"),
        ("conditions: []\n", "spec.yaml", "no conditions"),
        ("conditions: [\n", "spec.yaml", "not valid YAML"),
        ("wind,sigma\n17.5,0.9\n17.5,30\n", "spec.csv", "condition 2: sigma: turbulence.sigma = 30.0: expected"),
        ("wind,sigma\n17.5,0.9,3\n", "spec.csv", "condition 1: more cells than the header has columns"),
        ("wind: 1\n", "spec.txt", "expected a sweep spec ending in .yaml, .yml or .csv"),
    ],
)
def test_bad_specs_exit_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, name: str,
                                        fragment: str) -> None:
    status = main(["sweep", "--spec", _spec(tmp_path, text, name), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1, err
    assert fragment in err[0]
    assert not (tmp_path / "out").exists()  # validated before anything is run or written


def test_sweep_argument_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "--spec", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "cannot read the sweep spec" in capsys.readouterr().err
    spec = _spec(tmp_path, SMALL_SPEC)
    assert main(["sweep", "--spec", spec, "--out", str(tmp_path / "o"), "--jobs", "0"]) == 2
    assert "--jobs 0: expected at least 1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:
        main(["sweep", "--spec", spec, "--out", str(tmp_path / "o"), "--jobs", "2", "--scheduler", "tcp://h:1"])
    assert stop.value.code == 2 and "not allowed with argument" in capsys.readouterr().err


def test_scheduler_without_distributed_installed_says_how_to_install(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    status = main(["sweep", "--spec", _spec(tmp_path, SMALL_SPEC), "--out", str(tmp_path / "o"),
                   "--scheduler", "tcp://127.0.0.1:8786"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert "--scheduler needs dask.distributed, which is not installed: pip install 'tether_sim[dask]'" in err[0]


def test_the_core_imports_and_runs_without_dask() -> None:
    code = (
        "import sys\n"
        "sys.modules['dask'] = None; sys.modules['distributed'] = None\n"
        "import math\n"
        "import tether_sim.cli, tether_sim.studies, tether_sim.sweep\n"
        "from tether_sim.parallel import run_tasks\n"
        "assert run_tasks(math.sqrt, [9.0, 4.0, 1.0], jobs=2) == [3.0, 2.0, 1.0]\n"
        "assert 'distributed' not in [m for m in sys.modules if sys.modules[m] is not None]\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr


def test_progress_bar_on_a_terminal_only(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    assert parallel.run_tasks(math.sqrt, [1.0, 4.0], jobs=1, desc="sqrt") == [1.0, 2.0]
    assert capsys.readouterr().err == ""  # stderr is not a terminal here: quiet
    monkeypatch.setattr(parallel, "_bar_enabled", lambda: True)
    assert parallel.run_tasks(math.sqrt, [1.0, 4.0], jobs=1, desc="sqrt") == [1.0, 2.0]
    err = capsys.readouterr().err
    assert "sqrt: 100%" in err and "2/2 [" in err and "run/s" in err  # count, time left, rate
    with parallel.fraction_bar("one run", 50.0) as bar:
        assert bar is not None
        for k in range(1, 11):
            bar(k / 10)
    err = capsys.readouterr().err
    assert "one run: 100%" in err and "50/50 sim s" in err


# ------------------------------------------------------------------------------------------
# On a Dask distributed cluster
# ------------------------------------------------------------------------------------------


def _wait_for(condition: Callable[[], T | None], timeout: float, what: str) -> T:
    """Poll ``condition`` until it gives something (not None, not False), at most ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    distributed = require_extra("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                                  silence_logs=logging.CRITICAL) as local_cluster:
        yield local_cluster


def test_dask_gives_the_local_pools_results_bit_for_bit(cluster: Any, spec: Path, tmp_path: Path,
                                                        pool_sweep: tuple[Path, dict[str, Any]],
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "dask"
    status = main(["sweep", "--spec", str(spec), "--out", str(out), "--scheduler", cluster.scheduler_address])
    assert status == 0, capsys.readouterr().err
    # the files are equal byte for byte: every float in full precision, the failed run's error too
    for name in ("runs.csv", "conditions.csv"):
        assert (out / name).read_bytes() == (pool_sweep[0] / name).read_bytes(), name


def test_a_worker_killed_mid_sweep_loses_no_run(cluster: Any, spec: Path, tmp_path: Path,
                                                pool_sweep: tuple[Path, dict[str, Any]]) -> None:
    import distributed

    conditions: list[SweepCondition] = load_spec(spec, load_params())
    with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        client.wait_for_workers(2, timeout=60)
        pids_before = set(client.run(os.getpid).values())
        outcome: dict[str, Any] = {}

        def sweep() -> None:
            try:
                outcome["rows"] = run_sweep(conditions, scheduler=cluster.scheduler_address, progress=False)
            except BaseException as exc:  # reported below, in the test's thread
                outcome["error"] = exc

        runner = threading.Thread(target=sweep, daemon=True)
        runner.start()

        def busy_worker() -> str | None:
            busy = [w for w, keys in client.processing().items()
                    if any(str(k).startswith("sweep_worker") for k in keys)]
            return busy[0] if busy else None

        victim = _wait_for(busy_worker, 60.0, "a worker running a sweep task")
        os.kill(client.run(os.getpid, workers=[victim])[victim], signal.SIGKILL)
        runner.join(timeout=180.0)
        assert not runner.is_alive(), "the sweep did not finish after the worker was killed"
        assert "error" not in outcome, outcome.get("error")
        write_rows(tmp_path / "runs.csv", outcome["rows"])  # every row, the same numbers
        assert (tmp_path / "runs.csv").read_bytes() == (pool_sweep[0] / "runs.csv").read_bytes()
        # the scheduler saw the task(s) on the dead worker and ran them again elsewhere
        suspicious = client.run_on_scheduler(
            lambda dask_scheduler: sum(tp.suspicious for name, tp in dask_scheduler.task_prefixes.items()
                                       if name.startswith("sweep_worker")))
        assert suspicious >= 1
        # the nanny replaced the killed worker process
        client.wait_for_workers(2, timeout=60)
        _wait_for(lambda: set(client.run(os.getpid).values()) - pids_before, 60.0, "the restarted worker")


def test_bad_scheduler_addresses_are_one_line(tmp_path: Path, spec: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["sweep", "--spec", str(spec), "--out", str(tmp_path / "o"), "--scheduler", "no-port-here"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "not a scheduler address" in err[0], err
    # nothing listens on port 1: connection refused until the (shortened) connect timeout
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"}
    result = subprocess.run(
        [sys.executable, "-m", "tether_sim.cli", "sweep", "--spec", str(spec), "--out", str(tmp_path / "o"),
         "--scheduler", "tcp://127.0.0.1:1"], capture_output=True, text=True, timeout=120, check=False, env=env)
    err = result.stderr.strip().splitlines()
    assert result.returncode == 1 and len(err) == 1, result.stderr
    assert "cannot reach the Dask scheduler" in err[0]


def test_a_sweep_runs_gusts_and_drives_the_winch(tmp_path: Path) -> None:
    """``study: gust`` runs the one-cosine gust of the condition's ``gust.*`` keys (the same run as ``tether-sim
    discrete``); ``winch_profile`` drives the winch through a turbulence run, and the deployed length follows the
    profile: ramps of 4 s (0.375 m/s^2, inside the drive's 0.5 m/s^2) and 56 s at 1.5 m/s haul 90 m in, the area
    of the profile (the drive's first-order lag delays the speed but keeps its area once settled, 36 s later),
    to within one step's travel at 1.5 m/s (0.15 m: the command is sampled at each step's start)."""
    (tmp_path / "haul.csv").write_text("t_s,speed_mps\n0,0\n4,-1.5\n60,-1.5\n64,0\n")
    spec = _spec(tmp_path, "defaults: {duration: 100, seed_base: 1, seeds: 1}\nconditions:\n"
                 "  - {name: gust, study: gust, wind: 20, gust.speed: 8.22, gust.length: 131.2, gust.start: 5.0}\n"
                 "  - {name: haul, wind: 20, sigma: 0.9, winch_profile: haul.csv}\n")
    base = load_params()
    gust_row, haul_row = run_sweep(load_spec(spec, base), jobs=1, progress=False)
    assert gust_row["error"] == "" and haul_row["error"] == ""
    from tether_sim.params import with_overrides
    from tether_sim.studies import run_discrete

    alone = run_discrete(with_overrides(base, {"wind.speed": 20.0, "gust.speed": 8.22, "gust.length": 131.2,
                                               "gust.start": 5.0, "turbulence.duration": 100.0}), 100.0)
    assert gust_row["tension_top_max_N"] == alone.summary["tension_top_max_N"]
    assert gust_row["tether_length_min_m"] is None  # no winch in that run
    assert haul_row["tether_length_max_m"] == 980.0
    assert haul_row["tether_length_min_m"] == pytest.approx(980.0 - 90.0, abs=0.15)
