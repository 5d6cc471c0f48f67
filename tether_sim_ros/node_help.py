"""``NODE --help``: a node's parameters (name, default, unit, meaning, allowed values), printed without ROS.

Every node module states its own parameters in ``PARAMETERS`` (:class:`~tether_sim_ros.parameters.NodeParameter`)
and, where it states them, the physics sections it declares in ``PHYSICS`` (dotted keys or sections of
:func:`tether_sim.params.parameter_specs`; a module without ``PHYSICS`` is listed by its own parameters
and a pointer to ``tether-sim params``). :func:`help_requested` looks at the arguments before
``--ros-args`` only, so ``-h`` meant for ROS (``--ros-args -h``) is left to rclpy. The same rows make
the node-parameter table of ``docs/ros.md`` (:func:`node_parameter_table`, written by
``tools/update_readme_params.py``).
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Sequence
from types import ModuleType
from typing import Any

from tether_sim.params import flatten, load_params, parameter_specs

from .parameters import NodeParameter

__all__ = ["NODE_MODULES", "help_requested", "help_text", "node_parameter_table"]

_UNSTATED = object()

NODE_MODULES = ("gust_node.node", "aerostat_node.node", "recorder_node.node", "replay_node.node",
                "winch_controller.node")
"""The suite's node modules, in the order the docs list them."""


def help_requested(args: Sequence[str] | None) -> bool:
    """True when ``-h`` or ``--help`` comes before ``--ros-args`` (``args`` None: the process's own)."""
    argv = list(sys.argv[1:] if args is None else args)
    if "--ros-args" in argv:
        argv = argv[: argv.index("--ros-args")]
    return "-h" in argv or "--help" in argv


def _shown(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(str(v) for v in value) + "]" if value else "[] (empty)"
    return '""' if value == "" else str(value)


def _physics_rows(physics: Iterable[str]) -> list[tuple[str, str, str, str, str]]:
    selection = list(physics)
    params = load_params()
    values = flatten({name: getattr(params, name) for name in params.__dataclass_fields__})
    return [(s.name, _shown(values[s.name]), s.unit, s.doc, s.allowed) for s in parameter_specs()
            if s.name in selection or s.name.split(".")[0] in selection]


def _own_rows(own: Sequence[NodeParameter]) -> list[tuple[str, str, str, str, str]]:
    return [(p.name, _shown(p.default), p.unit, p.description + (" (read-only: set at start)" if p.read_only else ""),
             p.allowed()) for p in own]


def help_text(module: ModuleType, name: str) -> str:
    """The text ``NAME --help`` prints: what the node is, how to set a parameter, then every parameter."""
    summary = (module.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
    lines = [
        f"usage: {name} [--help] [--ros-args -p KEY:=VALUE ... | --params-file FILE]",
        "",
        summary,
        "",
        "Set a parameter at start with --ros-args -p KEY:=VALUE (several -p allowed), or load",
        "config/kari_32m.yaml with --ros-args --params-file FILE; at run time: tether-sim-ros param set.",
        "An invalid value at start exits with status 2 and one line naming the key and its range.",
        "",
        f"{name}'s own parameters (name, default, unit: meaning; allowed values):",
    ]
    for key, default, unit, meaning, allowed in _own_rows(getattr(module, "PARAMETERS", ())):
        lines.append(f"  {key} = {default} [{unit}]: {meaning}; {allowed}")
    physics = getattr(module, "PHYSICS", _UNSTATED)
    lines.append("")
    if physics is _UNSTATED:
        lines.append("Physics parameters, where this node declares them: `tether-sim params` lists every key "
                     "with its default.")
    elif not list(physics):
        lines.append("Physics parameters: none.")
    else:
        lines.append(f"Physics parameters ({', '.join(physics)}; defaults of config/kari_32m.yaml):")
        for key, default, unit, meaning, allowed in _physics_rows(physics):
            lines.append(f"  {key} = {default} [{unit}]: {meaning}; {allowed}")
    return "\n".join(lines) + "\n"


def node_parameter_table(modules: Sequence[ModuleType]) -> str:
    """Markdown: every node's own parameters (node, parameter, default, unit, allowed, meaning)."""
    lines = ["| node | parameter | default | unit | allowed | meaning |", "|---|---|---|---|---|---|"]
    for module in modules:
        for key, default, unit, meaning, allowed in _own_rows(getattr(module, "PARAMETERS", ())):
            cell = meaning.replace("|", "\\|")
            lines.append(f"| {module.NAME} | `{key}` | {default} | {unit} | {allowed} | {cell} |")
    return "\n".join(lines) + "\n"
