"""Two Monte Carlo studies of the same runs (same seeds and samples; `syntrack montecarlo`
with and without `--set controller_impl=c-float`), compared run by run: for a metric, the
largest and mean relative difference of B against A, and how many runs diverged in each.
Writes JSON to --out and prints it. Standard library only.

    python3 c/tools/compare_runs.py A/runs.csv B/runs.csv --metric steady.rmse_position_m \
        --out compare.json
"""

from __future__ import annotations

import argparse
import csv
import json
import math


def rows(path: str) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--metric", default="steady.rmse_position_m")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    a, b = rows(args.a), rows(args.b)
    if [r["seed"] for r in a] != [r["seed"] for r in b]:
        raise SystemExit("the two studies are not of the same runs (seeds differ)")
    diffs = []
    for ra, rb in zip(a, b, strict=True):
        x, y = float(ra[args.metric]), float(rb[args.metric])
        if math.isfinite(x) and math.isfinite(y):
            diffs.append(abs(y - x) / abs(x))
    diverged = {name: sum(1 for r in runs if r.get("diverged", "False") not in ("False", "0", ""))
                for name, runs in (("a", a), ("b", b))}
    report = {"runs": len(a), "metric": args.metric, "compared": len(diffs),
              "max_rel_diff": max(diffs), "mean_rel_diff": sum(diffs) / len(diffs),
              "diverged_a": diverged["a"], "diverged_b": diverged["b"]}
    with open(args.out, "w") as f:
        json.dump(report, f, indent=1)
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
