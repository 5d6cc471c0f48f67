"""The note's published data: one file (tether_sim/data/note_kari_32m.json), one loader, one comparison."""

from __future__ import annotations

import pytest

from tether_sim.note import note_data
from tether_sim.params import load_params
from tether_sim.studies import TABLE3_PUBLISHED, table3_conditions


def test_table3_has_the_notes_24_conditions_and_10_published_rows():
    note = note_data()
    assert len(note.table3_conditions) == 24 and (4.1, 12.5) not in note.table3_conditions
    assert table3_conditions() == note.table3_conditions
    assert set(note.published) == {(s, u) for s in (0.9, 2.5) for u in (12.5, 17.5, 22.5, 27.5, 32.5)}
    assert note.published_winds == (12.5, 17.5, 22.5, 27.5, 32.5)
    assert TABLE3_PUBLISHED[(0.9, 12.5)] == (0.845, 4591.7, 436.0)  # as typed from the note
    assert TABLE3_PUBLISHED[(2.5, 32.5)] == (2.327, 7783.8, 966.5)


def test_published_means_are_the_average_of_the_two_rows():
    assert note_data().mean_reaction(12.5) == pytest.approx(0.5 * (4591.7 + 4520.6), rel=1e-15)
    with pytest.raises(KeyError, match="publishes"):
        note_data().mean_reaction(20.0)


def test_spread_is_compared_per_unit_simulated_intensity():
    # Table 3 gives the std at the *simulated* intensity; per m/s of it the two rows measure one gain
    note = note_data()
    assert note.spread_per_sigma(12.5) == pytest.approx(0.5 * (436.0 / 0.845 + 1163.2 / 2.557), rel=1e-15)
    assert note.spread_per_sigma(12.5, 0.9) == pytest.approx(436.0 / 0.845, rel=1e-15)
    # a run with the note's std at our (different) intensity is low by the intensity ratio
    assert note.spread_residual_percent(436.0, 0.886, 12.5, 0.9) == pytest.approx(100 * (0.845 / 0.886 - 1), rel=1e-12)
    assert note.spread_residual_percent(436.0 / 0.845, 1.0, 12.5, 0.9) == pytest.approx(0.0, abs=1e-12)


def test_the_default_configuration_carries_the_notes_tables():
    """config/kari_32m.yaml takes Tables 1 and 2 and the aerodynamic fits of the note unchanged."""
    note, p = note_data(), load_params()
    assert (p.tether.length, p.tether.diameter, p.tether.mass_per_length, p.tether.elastic_modulus) == (
        note.tether["length_m"], note.tether["diameter_m"], note.tether["mass_per_length_kg_per_m"],
        note.tether["elastic_modulus_Pa"])
    t = note.tether
    assert (p.tether.drag_tangential, p.tether.drag_normal) == (t["drag_tangential"], t["drag_normal"])
    assert (p.hull.weight, p.hull.buoyancy, p.hull.mass, p.hull.pitch_inertia, p.hull.volume, p.hull.length,
            p.hull.diameter) == tuple(note.hull[k] for k in ("weight_kg", "buoyancy_kg", "mass_kg",
                                                              "pitch_inertia_kg_m2", "volume_m3", "length_m",
                                                              "diameter_m"))
    assert {k: getattr(p.aero, k) for k in note.aero} == note.aero
    g = note.reference_gust
    assert (p.wind.speed, p.gust.speed, p.gust.length) == (g["wind_mps"], g["gust_speed_mps"], g["gust_length_m"])
    assert (p.turbulence.scale, p.turbulence.duration) == (note.turbulence["scale_m"], note.turbulence["duration_s"])
