#!/usr/bin/env python3
"""Regenerate the README's parameter table from the code and config/kari_32m.yaml (`tether-sim params`)."""

from pathlib import Path

from tether_sim.cli import parameter_table
from tether_sim.params import load_params

START, END = "<!-- params-table:start -->\n", "<!-- params-table:end -->"
readme = Path(__file__).resolve().parent.parent / "README.md"
text = readme.read_text()
head, rest = text.split(START, 1)
_, tail = rest.split(END, 1)
readme.write_text(head + START + parameter_table(load_params()) + END + tail)
print(f"updated {readme}")
