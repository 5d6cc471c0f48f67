"""Regenerate tether_sim/data/ros_interfaces.json from the installed ROS 2 message packages.

The file ships the full ``ros2msg`` schema text and the RIHS01 type hash of every message type the
node suite uses (tether_sim.interfaces.SUITE_TYPES), so offline bags need no ROS installation.
Run it (in the venv with requirements-ros.txt installed) after changing SUITE_TYPES or the ROS pins:

    .venv/bin/python tools/gen_ros_interfaces.py

test/test_bag.py checks that the committed file matches the installed wheels.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tether_sim.interfaces import SUITE_TYPES, build_definition  # noqa: E402

OUTPUT = ROOT / "tether_sim" / "data" / "ros_interfaces.json"


def generate() -> dict:
    """The JSON document for the installed message packages."""
    types = {}
    for name in SUITE_TYPES:
        found = build_definition(name)
        if not found.type_hash:
            raise SystemExit(f"no type hash for {name}: are the ROS 2 Jazzy wheels installed?")
        types[name] = {"definition": found.text, "type_hash": found.type_hash}
    return {
        "generator": "tools/gen_ros_interfaces.py",
        "source": "ros-jazzy-common-interfaces==5.3.6 (share/<pkg>/msg/*.msg and *.json)",
        "types": types,
    }


def render(document: dict) -> str:
    return json.dumps(document, indent=1, sort_keys=True) + "\n"


def main() -> int:
    OUTPUT.write_text(render(generate()), encoding="utf-8")
    print(f"wrote {OUTPUT.relative_to(ROOT)} ({len(SUITE_TYPES)} types)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
