"""aerostat_node's own parameters (beside the physics table's sections it uses, :mod:`tether_sim.params`):
declared by the node (:class:`tether_sim_ros.parameters.ParameterSet`), listed by ``--help`` and
docs/aerostat_node_parameters.md (``tools/gen_node_parameters.py``)."""

from __future__ import annotations

from tether_sim.messages import WINCH_JOINT_COMMAND_TOPIC, WINCH_JOINT_STATE_TOPIC
from tether_sim_ros.parameters import NodeParameter

__all__ = ["ELSEWHERE", "PARAMETERS", "PHYSICS"]

PHYSICS = ("tether", "sim", "ground", "environment", "atmosphere", "wind", "hull", "aero", "winch")
"""The sections of the parameter table this node uses."""
ELSEWHERE = {"gust": "gust_node", "turbulence": "gust_node"}
"""The table's other sections: they shape the wind gust_node publishes (declared, refused at run time)."""

PARAMETERS = (
    NodeParameter("mode", "realtime", "'realtime': paced to the wall clock; 'fast': as fast as the wind comes, "
                  "publishing /clock", kind=str, choices=("realtime", "fast"), read_only=True),
    NodeParameter("output_rate", 0.0, "rate of pose, twist, odom, loads and tensions in simulated time; 0: every "
                  "step (1/sim.dt)", "Hz", lo=0.0, hi=1000.0),
    NodeParameter("shape_rate", 5.0, "rate of tether/shape in simulated time", "Hz", lo=0.0, lo_open=True, hi=1000.0),
    NodeParameter("diagnostics_rate", 1.0, "rate of /diagnostics in simulated time (and at once on an ERROR)", "Hz",
                  lo=0.0, lo_open=True, hi=100.0),
    NodeParameter("max_wind_speed", 100.0, "a /wind message faster than this is refused", "m/s", lo=0.0,
                  lo_open=True, hi=200.0),
    NodeParameter("duration", 0.0, "stop (exit 0) after this much simulated time; 0: run until stopped", "s",
                  lo=0.0, hi=1.0e7),
    NodeParameter("wait_for_subscribers", 0, "before step 0, wait until every output topic has at least this many "
                  "subscribers (a recorder that must see everything)", kind=int, lo=0, hi=100, at_once=False),
    NodeParameter("max_catchup_steps", 3, "realtime: steps taken at once to catch up before the schedule slips",
                  kind=int, lo=1, hi=100),
    NodeParameter("winch_joint_command_topic", WINCH_JOINT_COMMAND_TOPIC, "sensor_msgs/JointState reel-speed "
                  "commands, ros2_control topic-based convention: the velocity (m/s, + pays out) of the joint "
                  "named 'winch'", kind=str, read_only=True),
    NodeParameter("winch_joint_state_topic", WINCH_JOINT_STATE_TOPIC, "sensor_msgs/JointState of the winch joint "
                  "(as /winch/state), ros2_control topic-based convention", kind=str, read_only=True),
)
