#!/usr/bin/env python3
"""Print the published-against-ours comparison of a `tether-sim table3` run as a Markdown table.

    python tools/table3_markdown.py OUT_DIR/table3.json [--all]

Without --all only the conditions the note published (tether_sim/data/note_kari_32m.json,
docs/model.md §7) are shown. A last line lists the mean reaction's diff of every published row and
how many are within 5 % (the target on the means).
"""

import json
import sys

from tether_sim.note import note_data


def ground_cell(row: dict) -> str:
    """The ground column: time in contact and the longest grounded stretch (``sim.below_anchor:
    contact``, whose summaries carry ``ground_contact_s``), else how often and how deep the tether
    passed below the anchor (``warn``: the note's model, no ground)."""
    if "ground_contact_s" in row:
        seconds = row["ground_contact_s"]
        return f"on the ground {seconds:.0f} s, up to {row['grounded_length_max_m']:.0f} m" if seconds > 0 else "never"
    below = row.get("below_anchor_steps", 0)
    return f"{below} steps below, deepest {row['below_anchor_deepest_m']:.2f} m" if below else "never"


def main() -> None:
    rows = json.load(open(sys.argv[1], encoding="utf-8"))
    show_all = "--all" in sys.argv[2:]
    print("| sigma_w target | U (m/s) | sigma_w simulated: note / ours | mean reaction (N): note / ours / diff "
          "| std of reaction (N): note / ours / diff | tether on the ground / below the anchor |")
    print("|---|---|---|---|---|---|")
    mean_diffs = []
    for row in rows:
        key = (row["gust_sigma_target_mps"], row["wind_mps"])
        published = note_data().published_tuple(*key)
        if published is None and not show_all:
            continue
        if row.get("error"):
            print(f"| {key[0]} | {key[1]} | — | — | — | run failed: {row['error']} |")
            continue
        sim, mean, std = row["gust_sigma_simulated_mps"], row["tension_top_mean_N"], row["tension_top_std_N"]
        ground = ground_cell(row)
        if published is None:
            print(f"| {key[0]} | {key[1]} | — / {sim:.3f} | — / {mean:.0f} / — | — / {std:.0f} / — | {ground} |")
            continue
        p_sim, p_mean, p_std = published
        mean_diff, std_diff = 100 * (mean / p_mean - 1), 100 * (std / p_std - 1)
        mean_diffs.append((key, mean_diff))
        print(f"| {key[0]} | {key[1]} | {p_sim:.3f} / {sim:.3f} | {p_mean:.0f} / {mean:.0f} / {mean_diff:+.1f} % "
              f"| {p_std:.0f} / {std:.0f} / {std_diff:+.1f} % | {ground} |")
    published_keys = sorted(note_data().published)
    done = dict(mean_diffs)
    cells = [f"{s:g} / {u:g}: {done[(s, u)]:+.1f} %" if (s, u) in done else f"{s:g} / {u:g}: failed"
             for s, u in published_keys]
    within = sum(1 for k in published_keys if k in done and abs(done[k]) < 5.0)
    print(f"\nMean reaction against the note, sigma_w / U: {'; '.join(cells)} "
          f"({within} of {len(published_keys)} within 5 %).")


if __name__ == "__main__":
    main()
