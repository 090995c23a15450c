#!/usr/bin/python3
"""coseek's Fast Marching against scikit-fmm on the same grids (docs/fmm.md).

Runs `coseek bench fmm --dump DIR` (which writes each grid's blocked mask and coseek's travel
times as .npy, and prints coseek's solve times), then skfmm.travel_time(phi, speed, dx, order=1)
on the same masks, and prints per grid the time ratios (thread CPU time, robust on a shared
machine, and wall time), whether the reached cells are the same, and
the largest difference of arrival times (in seconds and in cells' travel times).

usage: /usr/bin/python3 bench/fmm_vs_skfmm.py [--coseek build/bin/coseek] [--repetitions 5]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

try:
    import skfmm
except ImportError:
    sys.exit("scikit-fmm is missing: install python3-scikit-fmm (Debian) and run with /usr/bin/python3")


def skfmm_times(blocked, source_rc, dx, speed_mps):
    phi = np.ones(blocked.shape)
    phi[source_rc] = -1.0  # zero contour half a cell around the source cell
    phi = np.ma.MaskedArray(phi, mask=blocked.astype(bool))
    speed = np.full(blocked.shape, speed_mps)
    t0, c0 = time.perf_counter(), time.thread_time()
    t = skfmm.travel_time(phi, speed, dx=dx, order=1)
    ms, cpu_ms = (time.perf_counter() - t0) * 1e3, (time.thread_time() - c0) * 1e3
    out = np.full(blocked.shape, np.inf)
    reached = ~np.ma.getmaskarray(t)
    out[reached] = np.asarray(t)[reached]
    return out, ms, cpu_ms


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--coseek", default=os.path.join(here, "..", "build", "bin", "coseek"))
    ap.add_argument("--repetitions", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        res = subprocess.run([args.coseek, "--quiet", "bench", "fmm", "--dump", d,
                              "--repetitions", str(args.repetitions)],
                             check=True, capture_output=True, text=True)
        ours = json.loads(res.stdout)
        info = json.load(open(os.path.join(d, "grids.json")))
        report = {"grids": {}, "incremental": ours["incremental"]}
        for name, g in info.items():
            blocked = np.load(os.path.join(d, name + "_blocked.npy"))
            t_ours = np.load(os.path.join(d, name + "_coseek.npy"))
            src = (g["source_row"], g["source_col"])
            runs = [skfmm_times(blocked, src, g["resolution_m"], g["speed_mps"])
                    for _ in range(args.repetitions)]
            t_sk = runs[0][0]
            sk_ms = float(np.median([r[1] for r in runs]))
            sk_cpu = float(np.median([r[2] for r in runs]))
            same_cells = bool(np.array_equal(np.isfinite(t_ours), np.isfinite(t_sk)))
            both = np.isfinite(t_ours) & np.isfinite(t_sk)
            diff = float(np.max(np.abs(t_ours[both] - t_sk[both]))) if both.any() else 0.0
            cell_s = g["resolution_m"] / g["speed_mps"]
            co_ms = ours["grids"][name]["solve_ms"]
            co_cpu = ours["grids"][name]["solve_cpu_ms"]
            report["grids"][name] = {
                "coseek_cpu_ms": co_cpu, "skfmm_cpu_ms": sk_cpu, "speedup_cpu": sk_cpu / co_cpu,
                "coseek_ms": co_ms, "skfmm_ms": sk_ms, "speedup": sk_ms / co_ms,
                "same_reached_cells": same_cells,
                "reached_cells": int(np.isfinite(t_ours).sum()),
                "max_abs_diff_s": diff, "max_abs_diff_cells": diff / cell_s,
            }
    print(json.dumps(report, indent=2))
    ok = all(v["same_reached_cells"] and v["max_abs_diff_cells"] <= 1.0
             for v in report["grids"].values())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
