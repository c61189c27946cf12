"""How long a long demonstration takes to read: PyYAML's pure-Python loader against libyaml's (issue 31).

    python benchmarks/yaml_load.py [--moves 5000]     (50 000: minutes, with PyYAML's loader)

Writes a demonstration of `--moves` moves (the shipped pybullet-open-loop's, repeated) to a temporary file and
times reading its text with each loader (one run each), then Demonstration.load, which refuses a file of more than
MAX_MOVES moves once it has read it. Results: benchmarks/results/yaml_load.json.
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import yaml

from lacectl.controllers.demonstration import MAX_MOVES, Demonstration
from lacectl.errors import ConfigError
from lacectl.files import PyYamlLoader, YamlLoader, read_yaml, yaml_text

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--moves", type=int, default=5000)
args = ap.parse_args()

shipped = read_yaml(Path(__file__).parents[1] / "lacectl/data/demonstrations/pybullet-open-loop.yaml", "demonstration")
ship = shipped["moves"]
data = {**shipped, "moves": [{"name": f"move {i}", "stage": 1, "left": list(ship[i % len(ship)]["left"]),
                              "right": list(ship[i % len(ship)]["right"])} for i in range(args.moves)]}   # no aliases
with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "long.yaml"
    path.write_text(yaml_text(data, sort_keys=False, default_flow_style=None, width=120))
    text = path.read_text()
    out = {"moves": args.moves, "bytes": len(text.encode()), "libyaml": yaml.__with_libyaml__, "seconds": {}}
    for name, loader in (("PyYAML's pure-Python loader (before)", PyYamlLoader),
                         ("libyaml's loader (now)", YamlLoader)):
        t = time.perf_counter()
        yaml.load(text, Loader=loader)
        out["seconds"][name] = round(time.perf_counter() - t, 3)
    t = time.perf_counter()
    try:
        Demonstration.load(str(path))
        outcome = "loaded"
    except ConfigError as e:
        outcome = f"refused: {str(e).split(': ', 1)[1]}"
    out["seconds"]["Demonstration.load"] = round(time.perf_counter() - t, 3)
    out["Demonstration.load"] = outcome
    out["max_moves"] = MAX_MOVES
    out["load_average"] = [round(x, 2) for x in os.getloadavg()]     # one run each: the machine's load matters
print(json.dumps(out, indent=2))
dest = Path(__file__).parent / "results" / "yaml_load.json"
dest.write_text(json.dumps(out, indent=2) + "\n")
