#!/usr/bin/env python3
"""Regenerate the generated tables of the README and docs/parameters.md from the code.

* README.md, between ``<!-- topics-table:start/end -->``: the topics (:data:`tether_sim.messages.TOPICS`);
* README.md, between ``<!-- node-params-table:start/end -->``: every node's own parameters (the nodes'
  ``PARAMETERS``, :func:`tether_sim_ros.node_help.node_parameter_table`; needs rclpy);
* docs/parameters.md, between ``<!-- params-table:start/end -->``: the physics parameters with the
  defaults of config/kari_32m.yaml (``tether-sim params``).

test/test_bag.py, test/test_params.py and test/test_ros_cli.py check that each copy is current.
Run it in the venv: ``.venv/bin/python tools/update_readme_params.py``.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tether_sim.cli import parameter_table  # noqa: E402
from tether_sim.messages import TOPICS  # noqa: E402
from tether_sim.params import load_params  # noqa: E402


def topic_table() -> str:
    """The topic table in Markdown (the rows test/test_bag.py expects)."""
    lines = ["| topic | type | frame | rate | from | meaning | sign convention |", "|---|---|---|---|---|---|---|"]
    lines += [f"| `{t.topic}` | `{t.type}` | {t.frame} | {t.rate} | {t.publisher} | {t.meaning} | {t.convention} |"
              for t in TOPICS]
    return "\n".join(lines) + "\n"


def replace_between(path: Path, marker: str, table: str) -> None:
    """Put ``table`` between ``<!-- marker:start -->`` and ``<!-- marker:end -->`` in ``path``."""
    start, end = f"<!-- {marker}:start -->\n", f"<!-- {marker}:end -->"
    text = path.read_text()
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    path.write_text(head + start + table + end + tail)
    print(f"updated {marker} in {path.relative_to(ROOT)}")


def main() -> int:
    from tether_sim_ros.node_help import NODE_MODULES, node_parameter_table

    readme = ROOT / "README.md"
    replace_between(readme, "topics-table", topic_table())
    modules = [importlib.import_module(name) for name in NODE_MODULES]
    replace_between(readme, "node-params-table", node_parameter_table(modules))
    replace_between(ROOT / "docs" / "parameters.md", "params-table", parameter_table(load_params()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
