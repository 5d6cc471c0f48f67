"""The command line: contract of `tether-sim cable`, and its errors."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from tether_sim.cli import main


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "tether_sim.cli", *args], capture_output=True, text=True, timeout=300, check=False
    )


def test_static_cable_json() -> None:
    result = _run("cable", "--top", "500", "835", "--wind", "0", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    for key in ("tension_top_N", "tension_ground_N", "tether_angle_top_deg", "tether_angle_ground_deg"):
        assert isinstance(summary[key], float)
    # no wind: the anchor carries the top's vertical load less the tether weight (2.88 kN)
    assert summary["tension_top_N"] > summary["tension_ground_N"]
    assert 0.0 < summary["tether_angle_ground_deg"] < summary["tether_angle_top_deg"] < 90.0


def test_heave_run_json(capsys: pytest.CaptureFixture[str]) -> None:
    status = main(["cable", "--top", "300", "900", "--wind", "20", "--heave", "2", "10", "--duration", "5", "--json"])
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    for end in ("tension_top", "tension_ground"):
        stats = summary[end]
        assert stats["min"] <= stats["mean"] <= stats["max"] and stats["std"] > 0.0
    assert 0.0 <= summary["top_position_error_max_m"] < 0.05
    # the static shape heads the output, the run starts from it
    assert summary["tension_top"]["min"] < summary["tension_top_N"] < summary["tension_top"]["max"]


@pytest.mark.parametrize(
    ("args", "status", "fragment"),
    [
        (["cable", "--top", "300"], 2, "--top: expected 2 arguments"),
        (["cable", "--top", "300", "abc"], 2, "'abc' is not a number"),
        (["cable", "--top", "300", "-5"], 2, "the top must be above the anchor"),
        (["cable", "--top", "300", "900", "--wind", "-3"], 2, "wind.speed = -3.0: expected a number in [0, 80]"),
        (["cable", "--top", "300", "900", "--duration", "5"], 2, "--duration needs --heave"),
        (["cable", "--top", "300", "900", "--heave", "2", "10"], 2, "need --duration"),
        (["cable", "--top", "300", "900", "--heave", "2", "-1", "--duration", "5"], 2, "period"),
        (["cable", "--top", "300", "900", "--set", "tether.nodes=2"], 2, "tether.nodes = 2: expected an integer"),
        (["cable", "--top", "300", "900", "--set", "tether.nodez=20"], 2, "tether.nodez: unknown parameter"),
        (["cable", "--top", "300", "900", "--config", "/nonexistent.yaml"], 2, "cannot read parameter file"),
        (["cable", "--top", "300", "1900"], 1, "out of reach"),
        (["bogus"], 2, "invalid choice"),
    ],
)
def test_bad_arguments_exit_nonzero_with_one_line(args: list[str], status: int, fragment: str) -> None:
    result = _run(*args)
    assert result.returncode == status, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert fragment in lines[-1]
    assert "Traceback" not in result.stderr


def test_help_explains_every_command() -> None:
    result = _run("--help")
    assert result.returncode == 0
    assert "cable" in result.stdout and "params" in result.stdout
    cable = _run("cable", "--help")
    for word in ("--top", "--heave", "--surge", "--duration", "--set", "--config", "top_position_error_max_m"):
        assert word in cable.stdout


def test_trim_json_contract() -> None:
    result = _run("trim", "--wind", "20", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    for key in ("pitch_deg", "alpha_deg", "tension_top_N", "tension_ground_N", "tether_angle_top_deg",
                "altitude_m", "downwind_offset_m"):
        assert isinstance(summary[key], float), key
    assert summary["tension_top_N"] > summary["tension_ground_N"] > 0.0


def test_discrete_writes_series_summary_and_figure(tmp_path) -> None:
    out = tmp_path / "gust"
    result = _run("discrete", "--duration", "12", "--gust-start", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    for column in ("t_s", "x_m", "z_m", "pitch_deg", "u_mps", "w_mps", "q_degps", "alpha_deg", "tension_top_N",
                   "tension_ground_N", "gust_w_mps"):
        assert column in header
    summary = json.loads((out / "summary.json").read_text())
    for key in ("tension_top_trim_N", "tension_top_max_N", "tension_top_min_N", "time_of_max_s"):
        assert isinstance(summary[key], float)
    assert summary["tension_top_max_N"] > summary["tension_top_trim_N"] > summary["tension_top_min_N"]
    assert (out / "fig2.png").stat().st_size > 10_000


def test_turbulence_ensemble(tmp_path) -> None:
    out = tmp_path / "turb"
    result = _run("turbulence", "--wind", "17.5", "--sigma", "0.9", "--duration", "20", "--seed", "3",
                  "--seeds", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert [run["seed"] for run in summary["runs"]] == [3, 4]
    for key in ("gust_sigma_simulated_mps", "tension_top_mean_N", "tension_top_std_N", "tension_top_max_N",
                "tension_top_min_N", "tension_ground_mean_N", "tension_ground_std_N"):
        assert key in summary["runs"][0]
        assert set(summary["ensemble"][key]) == {"mean", "std_across_seeds", "min", "max"}
    assert (out / "seed_3" / "turbulence.png").exists()


def test_table3_and_figures_run_short(tmp_path) -> None:
    """The study commands end to end on short runs (the real ones take minutes: docs/cli.md)."""
    result = _run("table3", "--duration", "4", "--jobs", "2", "--out", str(tmp_path / "t3"))
    assert result.returncode == 0, result.stderr
    rows = (tmp_path / "t3" / "table3.csv").read_text().splitlines()
    assert rows[0].startswith("gust_sigma_target_mps,wind_mps,gust_sigma_simulated_mps,tension_top_mean_N,"
                              "tension_top_std_N")
    assert len(rows) == 1 + 24
    assert (tmp_path / "t3" / "table3.png").exists()
    result = _run("figures", "--duration", "3", "--jobs", "2", "--out", str(tmp_path / "figs"))
    assert result.returncode == 0, result.stderr
    for name in ("fig2.png", "fig3.png", "fig4.png", "fig3.csv", "fig4.csv", "fig3_peaks.csv", "fig4_peaks.csv"):
        assert (tmp_path / "figs" / name).exists(), name


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["discrete", "--duration", "-1", "--out", "/tmp/x"], "--duration -1"),
        (["discrete", "--gust-length", "0", "--out", "/tmp/x"], "gust.length = 0.0: expected a number in (0"),
        (["turbulence", "--sigma", "-1", "--out", "/tmp/x"], "turbulence.sigma = -1.0"),
        (["turbulence", "--seeds", "0", "--out", "/tmp/x"], "--seeds 0"),
        (["table3", "--jobs", "0", "--out", "/tmp/x"], "--jobs 0"),
        (["trim", "--wind", "500"], "wind.speed = 500.0: expected a number in [0, 80]"),
        (["spectral", "--sigma", "0"], "--sigma 0: expected a gust intensity > 0 m/s"),
        (["spectral", "--table3"], "--table3 writes DIR/spectral_table3.csv: give --out DIR"),
        (["spectral", "--table3", "--wind", "20", "--out", "/tmp/x"], "--table3 runs the note's own winds"),
    ],
)
def test_study_commands_reject_bad_values(args: list[str], fragment: str) -> None:
    result = _run(*args)
    assert result.returncode == 2, result.stderr
    assert fragment in result.stderr.splitlines()[-1]


def test_spectral_writes_the_prediction_and_the_transfer_function(tmp_path) -> None:
    out = tmp_path / "spectral"
    result = _run(
        "spectral", "--wind", "12.5", "--sigma", "0.9", "--duration", "600", "--set", "tether.nodes=11",
        "--out", str(out), "--json",
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary == json.loads((out / "summary.json").read_text())
    # the band-limited intensity of a 0.9 m/s target on a 600 s grid, and a positive predicted spread
    assert 0.8 < summary["gust_sigma_simulated_mps"] < 0.9
    assert 0.0 < summary["tension_top_std_N"] < summary["tension_top_trim_N"]
    assert summary["least_damped_mode"]["growth_rate_per_s"] < 0.0
    rows = (out / "transfer.csv").read_text().splitlines()
    assert rows[0].startswith("frequency_hz,gust_psd_m2ps2_per_hz,tension_top_gain_N_per_mps")
    assert len(rows) == 1 + 600  # harmonics 1/600 .. 1 Hz
    assert (out / "spectral.png").stat().st_size > 10_000


def test_spectral_refuses_an_unstable_trim() -> None:
    # the default geometry with the note's static aerodynamics alone is unstable at 32.5 m/s (docs/results.md)
    result = _run("spectral", "--wind", "32.5", "--duration", "600", "--set", "tether.nodes=11",
                  "--set", "aero.rate_terms=none")
    assert result.returncode == 1
    assert "dynamically unstable" in result.stderr.splitlines()[-1]


def test_spectral_table3_scales_with_sigma_and_reports_unstable_winds(tmp_path) -> None:
    out = tmp_path / "st3"
    # the default geometry with the note's static aerodynamics alone (no pitch-rate terms), unstable above ~21 m/s
    result = _run("spectral", "--table3", "--duration", "600", "--set", "tether.nodes=11", "--set",
                  "aero.rate_terms=none", "--out", str(out), "--json")
    assert result.returncode == 0, result.stderr
    rows = json.loads((out / "spectral_table3.json").read_text())
    assert len(rows) == 24
    by_key = {(r["gust_sigma_target_mps"], r["wind_mps"]): r for r in rows}
    # a linear response: the 2.5 m/s row is the 0.9 m/s row times 2.5 / 0.9, to round-off
    low, high = by_key[(0.9, 12.5)], by_key[(2.5, 12.5)]
    assert high["tension_top_std_N"] == pytest.approx(low["tension_top_std_N"] * 2.5 / 0.9, rel=1e-12)
    assert not low["error"] and low["published_tension_top_std_N"] == 436.0
    # that trim is dynamically unstable at 32.5 m/s (docs/results.md): said per row, not hidden
    assert "dynamically unstable" in by_key[(0.9, 32.5)]["error"]
    summary = json.loads(result.stdout)
    assert summary["failed"] >= 5
    # failed rows carry no numbers (null in the JSON, which stays strict JSON)
    assert by_key[(0.9, 32.5)]["tension_top_std_N"] is None and "NaN" not in (out / "spectral_table3.json").read_text()
    # the spread per m/s of simulated intensity against the note's (436.0 N at 0.845 m/s for 0.9 / 12.5, Table 3),
    # worked out by hand here: the summary's range over the compared rows holds it
    by_hand = 100.0 * ((low["tension_top_std_N"] / low["gust_sigma_simulated_mps"]) / (436.0 / 0.845) - 1.0)
    low_diff, high_diff = (summary[f"spread_per_sigma_diff_vs_published_pct_{end}"] for end in ("min", "max"))
    assert low_diff - 1e-9 <= by_hand <= high_diff + 1e-9


def test_winch_profile_run_writes_series_summary_figure_and_bag(tmp_path) -> None:
    """A scripted haul-in of 20 s at 1 m/s (first-order drive, 0.5 m/s^2): the series has the length and the
    reel speed, the summary the length hauled in, and the bag the suite's topics."""
    profile = tmp_path / "profile.csv"
    profile.write_text("t_s,speed_mps\n0,-1.0\n20,-1.0\n20.1,0\n")
    out = tmp_path / "winch"
    bag = tmp_path / "winch.mcap"
    result = _run("winch", "--profile", str(profile), "--duration", "40", "--out", str(out), "--bag", str(bag))
    assert result.returncode == 0, result.stderr
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert "tether_length_m" in header and "reel_speed_mps" in header
    summary = json.loads((out / "summary.json").read_text())
    # the profile's area is 20.05 m; the drive's ramps and lag hold back as much at the start as they add after
    # the command stops (they delay the speed history, they do not change its area), so the winch hauls in that,
    # to within one step's travel at 1 m/s (0.1 m: the command is sampled at each step's start)
    assert summary["paid_out_m"] == pytest.approx(-20.05, abs=0.1)
    # the recorded length follows the recorded reel speed: each step's change is the trapezoid of the speeds at
    # its ends (the drive's speed is linear in time over a step), to round-off
    with open(out / "timeseries.csv", newline="") as stream:
        series = list(csv.DictReader(stream))
    t, length, speed = (np.array([float(r[k]) for r in series]) for k in ("t_s", "tether_length_m", "reel_speed_mps"))
    assert np.allclose(np.diff(length), 0.5 * (speed[1:] + speed[:-1]) * np.diff(t), rtol=0, atol=1e-6)
    assert summary["reel_speed_min_mps"] == pytest.approx(-1.0, abs=1e-6) and summary["winch_brake_at_end"]
    assert (out / "winch.png").stat().st_size > 10_000
    assert bag.stat().st_size > 10_000 and "messages" in result.stdout
    # the bag carries the winch's state like the live node: its last length is the run's last
    from tether_sim.bag import decode, read_bag

    states = [decode("sensor_msgs/msg/JointState", m.data) for m in read_bag(bag, ["/winch/state"])]
    assert len(states) == 401 and list(states[0].name) == ["winch"]
    assert states[0].position[0] == 980.0
    assert states[-1].position[0] == pytest.approx(summary["tether_length_end_m"], abs=1e-9)
    assert min(s.velocity[0] for s in states) == pytest.approx(-1.0, abs=1e-6)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (None, "--profile {path}: No such file or directory"),
        ("t_s,speed_mps\n0,0\n0,1\n", "--profile: winch profile row 2: time 0.0 s after 0.0 s"),
        ("t,v\n0,0\n", "expected a CSV with the columns t_s and speed_mps"),
    ],
)
def test_winch_refuses_a_bad_profile_with_one_line(tmp_path, text: str | None, fragment: str) -> None:
    path = tmp_path / "profile.csv"
    if text is not None:
        path.write_text(text)
    result = _run("winch", "--profile", str(path), "--duration", "10", "--out", str(tmp_path / "out"))
    assert result.returncode == 2, result.stderr
    assert fragment.format(path=path) in result.stderr.splitlines()[-1]
    assert "Traceback" not in result.stderr


def test_a_cold_cache_says_it_compiles_once_and_a_warm_one_says_nothing(tmp_path) -> None:
    """The first run with an empty numba cache prints the compiling notice once on stderr; the next run, which
    loads that cache, prints nothing about it (numba's compile event fires only on a cache miss)."""
    import os

    from tether_sim.jit import COMPILING_NOTICE, JIT_ENABLED

    if not JIT_ENABLED:
        pytest.skip("TETHER_SIM_JIT=0: nothing is compiled")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    command = [sys.executable, "-m", "tether_sim.cli", "cable", "--top", "300", "900", "--json"]
    cold = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False, env=env)
    assert cold.returncode == 0, cold.stderr
    assert cold.stderr.count(COMPILING_NOTICE) == 1, cold.stderr
    assert any((tmp_path / "cache").rglob("*.nbi"))  # the compiled code went to the cache asked for
    warm = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False, env=env)
    assert warm.returncode == 0 and COMPILING_NOTICE not in warm.stderr, warm.stderr
    assert json.loads(warm.stdout).keys() == json.loads(cold.stdout).keys()
