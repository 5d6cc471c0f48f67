"""package.xml against setup.py: every runtime dependency of the pip install has its rosdep key."""

from __future__ import annotations

import ast
import re
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

ROSDEP_KEY = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "numba": "python3-numba",
    "pyyaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "tqdm": "python3-tqdm",
    "mcap": "mcap-ros2-support",  # no key of its own: mcap-ros2-support's pip install brings it
    "mcap-ros2-support": "mcap-ros2-support",
    "rosbags": "python3-rosbags-pip",
}
"""The rosdep key (ros/rosdistro rosdep/python.yaml) that installs each pip requirement."""


def _install_requires() -> list[str]:
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "install_requires":
            return [re.split(r"[<>=!~ ;\[]", ast.literal_eval(item))[0].lower() for item in node.value.elts]
    raise AssertionError("setup.py has no install_requires")


def test_every_install_requirement_is_an_exec_depend_of_package_xml() -> None:
    """A dependency added to setup.py without its rosdep key would leave a colcon install without it."""
    depends = {e.text for e in ET.parse(ROOT / "package.xml").getroot().iter("exec_depend")}
    requirements = _install_requires()
    unknown = [r for r in requirements if r not in ROSDEP_KEY]
    assert not unknown, f"no rosdep key known for {unknown}: look it up in rosdistro and add it here and in package.xml"
    missing = sorted({ROSDEP_KEY[r] for r in requirements} - depends)
    assert not missing, f"package.xml lacks {missing}"
