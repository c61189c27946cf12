"""How often the backends agree: per pair, on how many benchmark conditions the stage-1 outcome is the same.

Reads the Table 3.1 runs each backend stored (`lacectl benchmark --out ...`), condition by condition,
and writes benchmarks/results/backend_agreement.json and .md. Usage:
    python benchmarks/backend_agreement.py [--policy open-loop closed-loop]
"""
from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

RESULTS = Path(__file__).parent / "results"
RUNS = {"pybullet": "table3_1", "mujoco": "table3_1_mujoco", "drake": "table3_1_drake"}   # folder per backend


def outcomes(backend: str, policy: str) -> dict:
    """{condition: stage-1 success} of `backend`'s stored run of its `policy` demonstration."""
    path = RESULTS / RUNS[backend] / f"{backend}-{policy}-stage1-benchmark.json"
    return {e["condition"]: bool(e["success"]["1"]) for e in json.loads(path.read_text())["episodes"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", nargs="+", default=["open-loop", "closed-loop"])
    args = ap.parse_args(argv)
    table, lines = {}, ["Stage-1 outcome agreement between backends, 100 benchmark conditions (start at rest; each "
                        "backend's own Table 3.1 run)", "",
                        "| policy | pair | same outcome | both lift | neither | only the first | only the second |",
                        "|---|---|---|---|---|---|---|"]
    for policy in args.policy:
        runs = {b: outcomes(b, policy) for b in RUNS}
        for a, b in itertools.combinations(RUNS, 2):
            keys = sorted(set(runs[a]) & set(runs[b]))
            pairs = [(runs[a][k], runs[b][k]) for k in keys]
            row = {"conditions": len(keys), "same": sum(x == y for x, y in pairs),
                   "both": sum(x and y for x, y in pairs), "neither": sum(not (x or y) for x, y in pairs),
                   "only_first": sum(x and not y for x, y in pairs), "only_second": sum(y and not x for x, y in pairs),
                   "successes": {a: sum(runs[a][k] for k in keys), b: sum(runs[b][k] for k in keys)}}
            table[f"{policy}: {a} vs {b}"] = row
            lines.append(f"| {policy} | {a} ({row['successes'][a]}) vs {b} ({row['successes'][b]}) | "
                         f"**{row['same']} / {row['conditions']}** | {row['both']} | {row['neither']} | "
                         f"{row['only_first']} | {row['only_second']} |")
    (RESULTS / "backend_agreement.json").write_text(json.dumps(table, indent=1) + "\n")
    (RESULTS / "backend_agreement.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
