"""A fault in the stepping code is a named failure of the streamed simulation, with the last good state held.

No ROS: :class:`tether_sim.simulation.StreamedSimulation` as the aerostat node drives it. The fault is
injected by replacing the coupled system's ``step`` for one call (a test-only patch); the oracle is the
state saved before the step, bit for bit, and a step after the reset that advances time by one ``sim.dt``.
"""

from __future__ import annotations

import numpy as np
import pytest

from tether_sim.params import load_params
from tether_sim.simulation import StreamedSimulation
from tether_sim.winch import CommandSourceError


@pytest.fixture(scope="module")
def streamed() -> StreamedSimulation:
    return StreamedSimulation(load_params())


def test_an_exception_in_the_step_holds_the_last_good_state_and_a_reset_resumes(streamed, monkeypatch):
    sim = streamed
    sim.reset(restart_wind=True)
    sim.receive(10.0, 20.0, 0.0)  # the mean wind at the anchor, held up to 10 s
    streamed.command_winch(1.0, "/winch/command")
    assert sim.advance() is not None and sim.advance() is not None
    before = sim.simulation.system.state_vector.copy(), sim.time, sim.simulation.winch.state

    def broken(*args, **kwargs):
        raise KeyError("injected fault")

    monkeypatch.setattr(sim.simulation.system, "step", broken)
    assert sim.advance() is None
    held_at = f"(t = {2 * sim.simulation.dt:.3f} s)"
    assert sim.failure.startswith(f"simulator error (KeyError), holding the last good state {held_at}")
    assert np.array_equal(sim.simulation.system.state_vector, before[0]) and sim.time == before[1]
    assert sim.simulation.winch.state == before[2]
    assert sim.advance() is None  # held: no step until the reset
    error = next(s for s in sim.statuses("n", "fast", None, 0) if s.name == "n: simulator")
    assert error.level == 2 and "KeyError" in error.message
    monkeypatch.undo()
    sim.reset(restart_wind=False)
    assert sim.failure == "" and sim.advance() is not None and sim.time == pytest.approx(sim.simulation.dt)


def test_a_front_end_fault_is_named_and_the_first_one_kept(streamed):
    sim = streamed
    sim.reset(restart_wind=True)
    sim.fail("publishing", OSError("broken pipe"))
    sim.fail("taking /wind", ValueError("later"))
    assert sim.failure == ("simulator error (OSError while publishing), holding the last good state (t = 0.000 s): "
                           "broken pipe")
    assert sim.advance() is None
    sim.reset(restart_wind=True)
    assert sim.failure == ""


def test_the_source_in_force_is_on_the_winch_status(streamed):
    sim = streamed
    sim.reset(restart_wind=True)
    sim.command_winch(0.3, "/winch/command")
    with pytest.raises(CommandSourceError, match="follows /winch/command"):
        sim.command_winch(-0.3, "/winch/joint_commands")
    winch = next(s for s in sim.statuses("n", "fast", None, 0) if s.name == "n: winch")
    assert winch.values["winch_command_source"] == "/winch/command"
    assert winch.values["winch_commands_other_source"] == "1"
    assert winch.message.endswith("commanded on /winch/command")
