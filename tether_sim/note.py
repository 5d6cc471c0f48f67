"""The note's published data, from its one home: ``tether_sim/data/note_kari_32m.json``.

:func:`note_data` reads the file once and returns a :class:`NoteData`: the note's Tables 1 and 2,
its aerodynamic fits, the reference gust and Table 3 (docs/model.md §7). The studies, the tools
and the tests take every published number from here. The comparisons against Table 3 live here
too, so that each is computed in one place:

* :meth:`NoteData.mean_reaction` -- the published mean tether reaction at a wind: the average of
  the note's two rows (sigma_w 0.9 and 2.5 m/s), which a trim should match;
* :meth:`NoteData.spread_per_sigma` and :meth:`NoteData.spread_residual_percent` -- the std of the
  tether reaction per m/s of *simulated* gust intensity, ours against the note's (the note's
  intensities scatter 0.82-0.90 m/s for a 0.9 m/s target, ours are deterministic, so the spreads
  are compared per unit of the intensity each run actually had).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

__all__ = ["NOTE_DATA_PATH", "NoteData", "PublishedRow", "note_data"]

NOTE_DATA_PATH = Path(__file__).resolve().parent / "data" / "note_kari_32m.json"


@dataclass(frozen=True)
class PublishedRow:
    """One published row of Table 3 (m/s, N)."""

    gust_sigma_target_mps: float
    wind_mps: float
    gust_sigma_simulated_mps: float
    tension_top_mean_N: float
    tension_top_std_N: float

    @property
    def spread_per_sigma(self) -> float:
        """Std of the tether reaction per m/s of simulated gust intensity (N s/m)."""
        return self.tension_top_std_N / self.gust_sigma_simulated_mps


@dataclass(frozen=True)
class NoteData:
    """The note's numbers (see the JSON file for units: every key names its unit)."""

    tether: dict[str, float]
    hull: dict[str, float]
    aero: dict[str, float]
    reference_gust: dict[str, float]
    turbulence: dict[str, float]
    table3_sigmas: tuple[float, ...]  #: the five target intensities sigma_w (m/s)
    table3_winds: tuple[float, ...]  #: the five mean winds U (m/s)
    table3_not_run: frozenset[tuple[float, float]]  #: (sigma, wind) pairs the note did not run
    published: dict[tuple[float, float], PublishedRow]  #: (sigma target, wind) -> the published row

    @property
    def table3_conditions(self) -> list[tuple[float, float]]:
        """The note's 24 (sigma_w, U) conditions, by sigma then wind."""
        return [(s, u) for s in self.table3_sigmas for u in self.table3_winds if (s, u) not in self.table3_not_run]

    @property
    def published_winds(self) -> tuple[float, ...]:
        """The mean winds with published rows."""
        return tuple(sorted({u for _, u in self.published}))

    def rows_at(self, wind_mps: float) -> list[PublishedRow]:
        rows = [r for (_, u), r in sorted(self.published.items()) if u == wind_mps]
        if not rows:
            raise KeyError(f"wind {wind_mps!r} m/s: the note publishes Table 3 rows at {self.published_winds} only")
        return rows

    def mean_reaction(self, wind_mps: float) -> float:
        """The published mean tether reaction (N) at ``wind_mps``: the average of its rows there."""
        rows = self.rows_at(wind_mps)
        return sum(r.tension_top_mean_N for r in rows) / len(rows)

    def spread_per_sigma(self, wind_mps: float, sigma_target: float | None = None) -> float:
        """The note's std per m/s of simulated intensity (N s/m): of the row ``(sigma_target, wind)``,
        or, without ``sigma_target``, the mean over its rows at that wind."""
        if sigma_target is not None:
            return self.published[(sigma_target, wind_mps)].spread_per_sigma
        rows = self.rows_at(wind_mps)
        return sum(r.spread_per_sigma for r in rows) / len(rows)

    def spread_residual_percent(
        self, tension_std_N: float, gust_sigma_simulated_mps: float, wind_mps: float, sigma_target: float | None = None
    ) -> float:
        """Our std per m/s of simulated intensity against the note's (:meth:`spread_per_sigma`), in percent."""
        ours = tension_std_N / gust_sigma_simulated_mps
        return 100.0 * (ours / self.spread_per_sigma(wind_mps, sigma_target) - 1.0)

    def published_tuple(self, sigma_target: float, wind_mps: float) -> tuple[float, float, float] | None:
        """``(simulated sigma, mean N, std N)`` of a published row, else None."""
        row = self.published.get((sigma_target, wind_mps))
        return None if row is None else (row.gust_sigma_simulated_mps, row.tension_top_mean_N, row.tension_top_std_N)


def _floats(section: dict[str, Any]) -> dict[str, float]:
    return {k: float(v) for k, v in section.items()}


@lru_cache(maxsize=1)
def note_data() -> NoteData:
    """The note's data, read once from :data:`NOTE_DATA_PATH`."""
    raw = json.loads(NOTE_DATA_PATH.read_text(encoding="utf-8"))
    table = raw["table3"]
    expected = ["gust_sigma_target_mps", "wind_mps", "gust_sigma_simulated_mps", "tension_top_mean_N",
                "tension_top_std_N"]
    if table["columns"] != expected:
        raise ValueError(f"{NOTE_DATA_PATH}: table3 columns {table['columns']}, expected {expected}")
    published = {}
    for values in table["published"]:
        row = PublishedRow(*map(float, values))
        published[(row.gust_sigma_target_mps, row.wind_mps)] = row
    return NoteData(
        tether=_floats(raw["tether"]),
        hull=_floats(raw["hull"]),
        aero=_floats(raw["aero"]),
        reference_gust=_floats(raw["reference_gust"]),
        turbulence=_floats(raw["turbulence"]),
        table3_sigmas=tuple(map(float, table["sigmas_mps"])),
        table3_winds=tuple(map(float, table["winds_mps"])),
        table3_not_run=frozenset((float(s), float(u)) for s, u in table["not_run"]),
        published=published,
    )
