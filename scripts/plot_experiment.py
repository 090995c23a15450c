#!/usr/bin/python3
"""Box plots of an experiment (thesis Figures 5.2-5.4): one PNG per metric, a box per condition.

Usage: /usr/bin/python3 scripts/plot_experiment.py DIR
Reads DIR/trials.csv (written by `coseek experiment`) and writes DIR/box_time_s.png,
DIR/box_duplicate_searches.png and DIR/box_total_distance_m.png. The PNGs carry no software
version or date, so the same trials.csv gives the same bytes with the same matplotlib.
"""

import csv
import os
import sys

METRICS = [
    ("time_s", "Total time taken per search task", "Time [s]"),
    ("duplicate_searches", "Total number of duplicate searches per search task",
     "Duplicate searches"),
    ("total_distance_m", "Total distance cost per search task", "Distance [m]"),
]
NAMES = {
    "none": "None",
    "robot_only": "Robot-only",
    "human_only": "Human-only",
    "bidirectional": "Bidirectional",
    "oracle": "Oracle",
}


def main(argv):
    if len(argv) != 2:
        print("usage: plot_experiment.py DIR", file=sys.stderr)
        return 2
    directory = argv[1]
    path = os.path.join(directory, "trials.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print(f"{path}: cannot read: {e.strerror}", file=sys.stderr)
        return 2
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (Debian: apt install python3-matplotlib)",
              file=sys.stderr)
        return 3

    conditions = []
    for row in rows:
        if row["condition"] not in conditions:
            conditions.append(row["condition"])
    for metric, title, label in METRICS:
        if rows and metric not in rows[0]:
            print(f"{path}: no column {metric}", file=sys.stderr)
            return 2
        data = [[float(r[metric]) for r in rows if r["condition"] == c] for c in conditions]
        fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
        ax.boxplot(data, showmeans=True)
        ax.set_xticks(range(1, len(conditions) + 1))
        ax.set_xticklabels([NAMES.get(c, c) for c in conditions])
        ax.set_title(title)
        ax.set_ylabel(label)
        ax.set_xlabel("Communication")
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(directory, f"box_{metric}.png"), metadata={"Software": None})
        plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
