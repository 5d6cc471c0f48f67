"""StreamingWind: the anchor record of /wind, growing sample by sample, convected like RecordedWind."""

from __future__ import annotations

import numpy as np
import pytest

from tether_sim.params import load_params, with_overrides
from tether_sim.wind import MeanWind, RecordedWind, StreamingWind, WindField


def test_same_convection_as_recorded_wind():
    times = np.arange(200) * 0.1
    wx = 20.0 + np.sin(times)
    wz = np.cos(0.7 * times)
    stream = StreamingWind(MeanWind(20.0), convection_speed=20.0)
    for sample in zip(times, wx, wz, strict=True):
        assert stream.append(*sample)
    record = RecordedWind(times, wx, wz, convection_speed=20.0)
    x = np.linspace(0.0, 400.0, 17)
    z = np.linspace(0.0, 800.0, 17)
    for t in (0.0, 3.3, 12.05, 19.9, 25.0):
        np.testing.assert_array_equal(stream.velocity(x, z, t), record.velocity(x, z, t))
    assert stream.vertical_gust_at_reference(np.array([5.0]))[0] == pytest.approx(float(np.interp(5.0, times, wz)))


def test_before_the_first_sample_the_mean_wind_and_then_the_first_sample_holds():
    stream = StreamingWind(MeanWind(18.0))
    wx, wz = stream.velocity(np.array([0.0, 300.0]), np.array([0.0, 500.0]), 1.0)
    np.testing.assert_array_equal(wx, [18.0, 18.0])
    np.testing.assert_array_equal(wz, [0.0, 0.0])
    assert stream.latest_time is None and not stream.covers(0.0)
    stream.append(0.0, 19.0, 0.5)
    assert stream.covers(0.0) and not stream.covers(0.1)
    wx, wz = stream.velocity(np.array([0.0, 300.0]), np.array([0.0, 500.0]), 2.0)
    np.testing.assert_array_equal(wx, [19.0, 19.0])


def test_refuses_old_samples_and_bad_values():
    stream = StreamingWind(MeanWind(20.0))
    assert stream.append(1.0, 20.0, 0.0)
    assert not stream.append(1.0, 21.0, 0.0)
    assert not stream.append(0.5, 21.0, 0.0)
    with pytest.raises(ValueError, match="wind_z"):
        stream.append(2.0, 20.0, float("nan"))
    with pytest.raises(ValueError, match="wind_x"):
        stream.append(2.0, 500.0, 0.0)
    assert len(stream) == 1


def test_discard_keeps_what_interpolation_needs_and_growth_keeps_the_record():
    stream = StreamingWind(MeanWind(20.0), capacity=16)
    for k in range(1000):
        stream.append(0.1 * k, 20.0 + 0.01 * k, 0.0)
    assert len(stream) == 1000
    before = stream.velocity(np.array([100.0]), np.array([0.0]), 60.0)
    stream.discard_before(50.0)
    assert stream.time[0] <= 50.0 < stream.time[1]
    np.testing.assert_array_equal(stream.velocity(np.array([100.0]), np.array([0.0]), 60.0), before)


def test_profile_and_tether_without_gusts():
    mean = MeanWind(20.0, "power_law", 0.14, 500.0, 1.0)
    stream = StreamingWind(mean, gusts_on_tether=False)
    stream.append(0.0, float(mean.speed_at(0.0)), 1.0)
    z = np.array([0.0, 250.0, 800.0])
    wx, wz = stream.velocity(np.zeros(3), z, 0.0)
    np.testing.assert_allclose(wx, mean.speed_at(z))
    np.testing.assert_array_equal(wz, [1.0, 1.0, 1.0])
    wx, wz = stream.velocity_on_tether(np.zeros(3), z, 0.0)
    np.testing.assert_allclose(wx, mean.speed_at(z))
    np.testing.assert_array_equal(wz, 0.0)


def test_anchor_samples_reproduce_the_field_at_the_hull():
    """The gust node's samples (field referenced at the anchor, 10 Hz) streamed downwind give the field the
    command line builds (referenced at the hull, onset x_hull/U later), to the interpolation error."""
    params = load_params()
    x_hull, speed = 546.5, params.wind.speed
    at_anchor = WindField.from_params(params, hull_x0=0.0, kind="gust")
    moved = with_overrides(params, {"gust.start": params.gust.start + x_hull / speed})
    at_hull = WindField.from_params(moved, hull_x0=x_hull, kind="gust")
    stream = StreamingWind(MeanWind.from_params(params.wind), reference_x=x_hull)
    for k in range(600):
        t = 0.1 * k
        wx, wz = at_anchor.velocity(np.zeros(1), np.zeros(1), t)
        stream.append(t, float(wx[0]), float(wz[0]))
    x = np.linspace(0.0, x_hull, 25)
    z = np.linspace(0.0, 800.0, 25)
    worst = 0.0
    for t in np.arange(0.0, 45.0, 0.05):
        expected = at_hull.velocity(x, z, t)[1]
        worst = max(worst, float(np.max(np.abs(stream.velocity(x, z, t)[1] - expected))))
    assert worst < 2e-3 * params.gust.speed  # linear interpolation of 10 Hz samples of a 6.6 s cosine
