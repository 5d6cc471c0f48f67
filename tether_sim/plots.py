"""PNG figures of the studies (matplotlib, off-screen)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from scipy.signal import welch

from .studies import TABLE3_PUBLISHED, RunResult


def plot_winch(result: RunResult, path: Path, title: str = "") -> None:
    """A winch run: deployed length, reel speed, the tensions at both ends, the hull's altitude and pitch."""
    c = result.columns
    t = c["t_s"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    axes[0, 0].plot(t, c["tether_length_m"], color="C0")
    axes[0, 0].set_ylabel("deployed length (m, unstretched)")
    axes[0, 1].plot(t, c["reel_speed_mps"], color="C1")
    axes[0, 1].set_ylabel("reel speed (m/s, + pays out)")
    axes[1, 0].plot(t, c["tension_top_N"], color="C0", label="at the hull")
    axes[1, 0].plot(t, c["tension_ground_N"], color="C1", label="at the drum")
    axes[1, 0].set_ylabel("tether tension (N)")
    axes[1, 0].legend(fontsize=8)
    axes[1, 1].plot(t, c["z_m"], color="C2")
    axes[1, 1].set_ylabel("hull altitude (m)")
    axes[2, 0].plot(t, c["pitch_deg"], color="C3", label="pitch")
    axes[2, 0].plot(t, c["alpha_deg"], color="C4", ls="--", label="angle of attack")
    axes[2, 0].set_ylabel("angle (deg)")
    axes[2, 0].legend(fontsize=8)
    axes[2, 0].set_xlabel("time (s)")
    axes[2, 1].plot(t, c["x_m"], color="C5")
    axes[2, 1].set_ylabel("hull downwind position (m)")
    axes[2, 1].set_xlabel("time (s)")
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title or "Scripted winch run")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_discrete(result: RunResult, path: Path, title: str = "") -> None:
    """The quantities of the note's Fig. 2: velocities, pitch rate and angle, tether reaction, positions."""
    c = result.columns
    t = c["t_s"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    ax = axes[0, 0]
    ax.plot(t, c["u_mps"], label="u (body, forward)")
    ax.plot(t, c["w_mps"], label="w (body, down)")
    ax.set_ylabel("mass-centre velocity (m/s)")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    ax.plot(t, c["q_degps"], color="C2")
    ax.set_ylabel("pitch rate q (deg/s, nose-up +)")
    ax = axes[1, 0]
    ax.plot(t, c["pitch_deg"], color="C3", label="pitch")
    ax.plot(t, c["alpha_deg"], color="C4", ls="--", label="angle of attack")
    ax.set_ylabel("angle (deg)")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.plot(t, c["tension_top_N"], color="C0", label="at the hull (tether reaction)")
    ax.plot(t, c["tension_ground_N"], color="C1", label="at the anchor")
    ax.set_ylabel("tether tension (N)")
    ax.legend(fontsize=8)
    ax = axes[2, 0]
    ax.plot(t, c["x_m"] - c["x_m"][0], label="mass centre x - x0")
    ax.plot(t, c["z_m"] - c["z_m"][0], label="mass centre z - z0")
    ax.plot(t, c["confluence_x_m"] - c["confluence_x_m"][0], ls="--", label="confluence point x - x0")
    ax.plot(t, c["confluence_z_m"] - c["confluence_z_m"][0], ls="--", label="confluence point z - z0")
    ax.set_ylabel("displacement from trim (m)")
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=7)
    ax = axes[2, 1]
    ax.plot(t, c["gust_w_mps"], color="C5")
    ax.set_ylabel("vertical gust at the hull (m/s)")
    ax.set_xlabel("time (s)")
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title or "Discrete gust response (cf. the note's Fig. 2)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_turbulence(result: RunResult, path: Path, title: str = "") -> None:
    """Time history, Welch spectrum and histogram of the tether reaction."""
    c = result.columns
    t, tension = c["t_s"], c["tension_top_N"]
    fs = 1.0 / float(np.median(np.diff(t)))
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    ax = axes[0, 0]
    ax.plot(t, tension, lw=0.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tension at the hull (N)")
    ax = axes[0, 1]
    ax.plot(t, c["gust_w_mps"], lw=0.5, color="C5")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("vertical gust at the hull (m/s)")
    ax = axes[1, 0]
    nperseg = min(len(tension), int(600 * fs))
    f, p = welch(tension - tension.mean(), fs=fs, nperseg=nperseg)
    ax.loglog(f[1:], p[1:])
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("tension PSD (N^2/Hz)")
    ax = axes[1, 1]
    ax.hist(tension, bins=60, density=True)
    ax.set_xlabel("tension at the hull (N)")
    ax.set_ylabel("probability density (1/N)")
    for a in axes.flat:
        a.grid(alpha=0.3)
    s = result.summary
    fig.suptitle(
        title
        or f"Turbulence: U = {s['wind_mps']:g} m/s, sigma_w = {s['gust_sigma_simulated_mps']:.3f} m/s simulated; "
        f"tension {s['tension_top_mean_N']:.0f} +- {s['tension_top_std_N']:.0f} N"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sweep(results: Sequence[RunResult], labels: Sequence[str], path: Path, title: str) -> None:
    """Tether reaction against time for each run of a sweep (the note's Figs. 3 and 4)."""
    fig, ax = plt.subplots(figsize=(10, 5.5))
    for result, label in zip(results, labels, strict=True):
        ax.plot(result.columns["t_s"], result.columns["tension_top_N"], label=label, lw=1.0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tension at the hull (N)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_peaks(x: Sequence[float], peaks: Sequence[float], trims: Sequence[float], path: Path, xlabel: str,
               title: str, log_x: bool = False) -> None:
    """Peak tether reaction (and the trim value) against the swept quantity."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(x, peaks, "o-", label="peak tension")
    ax.plot(x, trims, "k--", lw=0.8, label="trim tension")
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("tension at the hull (N)")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_table3(rows: Sequence[dict[str, Any]], path: Path, label: str = "") -> None:
    """Mean and standard deviation of the tether reaction, ours against the note's published rows."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for sigma, marker in ((0.9, "o"), (1.7, "v"), (2.5, "s"), (3.3, "^"), (4.1, "D")):
        mine = [r for r in rows if r["gust_sigma_target_mps"] == sigma and not r.get("error")]
        if not mine:
            continue
        winds = [r["wind_mps"] for r in mine]
        axes[0].plot(winds, [r["tension_top_mean_N"] for r in mine], marker + "-", label=f"ours, sigma {sigma}")
        axes[1].plot(winds, [r["tension_top_std_N"] for r in mine], marker + "-", label=f"ours, sigma {sigma}")
        published = [(u, TABLE3_PUBLISHED[(sigma, u)]) for u in winds if (sigma, u) in TABLE3_PUBLISHED]
        if published:
            axes[0].plot([u for u, _ in published], [p[1] for _, p in published], marker + "k--", mfc="none",
                         label=f"note, sigma {sigma}")
            axes[1].plot([u for u, _ in published], [p[2] for _, p in published], marker + "k--", mfc="none",
                         label=f"note, sigma {sigma}")
    axes[0].set_ylabel("mean tether reaction (N)")
    axes[1].set_ylabel("std of tether reaction (N)")
    for ax in axes:
        ax.set_xlabel("mean wind (m/s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Table 3: ours against the note {label}".strip())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_spectral(estimate: Any, path: Path, title: str = "") -> None:
    """Linear response (tether_sim.linear.SpectralEstimate): gain of the reaction per m/s of gust, and its PSD."""
    f = estimate.frequency_hz
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    axes[0].loglog(f, np.abs(estimate.response_top), label="at the hull (tether reaction)")
    axes[0].loglog(f, np.abs(estimate.response_ground), label="at the anchor", alpha=0.7)
    axes[0].set_ylabel("|H| (N per m/s of vertical gust)")
    axes[0].legend(fontsize=8)
    axes[1].loglog(f, np.abs(estimate.response_top) ** 2 * estimate.gust_psd, label="tether reaction PSD")
    axes[1].set_ylabel("PSD (N^2/Hz)")
    axes[1].set_xlabel("frequency (Hz)")
    axes[1].set_title(f"predicted std {estimate.tension_top_std_N:.0f} N at the hull, "
                      f"{estimate.tension_ground_std_N:.0f} N at the anchor", fontsize=9)
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(title or "Linearised tether response to vertical turbulence")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_design_load(fits: Sequence[tuple[str, Any, Any]], path: Path, quantile: float = 0.9,
                     title: str = "") -> None:
    """Per-seed maxima of the top tension on Gumbel probability paper, with the fitted distributions.

    ``fits``: (condition name, maxima in N, :class:`tether_sim.extremes.GumbelFit` or None). The
    reduced variate ``-ln(-ln F)`` on the vertical axis makes a Gumbel distribution a straight line;
    the maxima sit at Gringorten's plotting positions. The most probable maximum is where the line
    crosses 0 (F = 1/e), the ``quantile`` value where it crosses ``-ln(-ln quantile)``.
    """
    from .extremes import gringorten_positions

    fig, ax = plt.subplots(figsize=(9, 6))
    y_q = -np.log(-np.log(quantile))
    for i, (name, maxima, fit) in enumerate(fits):
        color = f"C{i % 10}"
        x = np.sort(np.asarray(maxima, float))
        if x.size == 0:
            continue
        y = -np.log(-np.log(gringorten_positions(x.size)))
        ax.plot(x / 1e3, y, "o", color=color, ms=5, label=f"{name}: {x.size} seeds")
        if fit is not None:
            yy = np.linspace(min(y.min(), -1.5) - 0.3, max(y.max(), y_q) + 0.5, 50)
            ax.plot((fit.location + fit.scale * yy) / 1e3, yy, "-", color=color, lw=1.2,
                    label=f"  Gumbel (ML): MPM {fit.most_probable / 1e3:.2f} kN, "
                          f"P{round(100 * quantile)} {fit.quantile(quantile) / 1e3:.2f} kN")
            ax.plot([fit.most_probable / 1e3, fit.quantile(quantile) / 1e3], [0.0, y_q], "s", color=color, ms=7,
                    mfc="none")
    ax.axhline(0.0, color="0.6", lw=0.8, ls=":")
    ax.axhline(y_q, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("largest top tension of one run (kN)")
    ax.set_ylabel("Gumbel reduced variate -ln(-ln F)")
    ticks = [0.05, 0.2, 1 / np.e, 0.5, 0.8, quantile, 0.95, 0.99]
    right = ax.secondary_yaxis("right", functions=(lambda v: v, lambda v: v))
    right.set_yticks([-np.log(-np.log(p)) for p in ticks])
    right.set_yticklabels([f"{p:.2f}" if p != 1 / np.e else "1/e (MPM)" for p in ticks])
    right.set_ylabel("probability of not being exceeded in one run")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(title or "Design load: Gumbel fit of the per-seed maxima (maximum likelihood)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
