#!/usr/bin/env python3
"""Independent reader of vvl's Rerun recordings (rerun-sdk from PyPI, pinned in
tools/requirements-rrd.txt to the crate's version).

Usage: rrd_read.py FILE.rrd [--values PATH ...]

Prints one JSON object on stdout:
  {"recordings": [{"application_id", "recording_id"}],
   "entities": {path: {"rows": N (temporal rows), "static_rows": N,
                       "timelines": [names], "components": [names]}},
   "values": {path: {"time": {timeline: [...]}, "columns": {component: [...]}}}}
`values` holds the temporal rows of the entities named with --values, sorted by the
first timeline, each cell as a Python list (or null).
"""
import json
import os
import sys

os.environ.setdefault("RERUN_ANALYTICS", "off")

import pyarrow as pa  # noqa: E402
from rerun.experimental import RrdReader  # noqa: E402


def index_values(arr):
    """Timeline column → numbers: durations in seconds, timestamps in ns, sequences as is."""
    if pa.types.is_duration(arr.type):
        return [None if v is None else v / 1e9 for v in arr.cast(pa.int64()).to_pylist()]
    if pa.types.is_timestamp(arr.type):
        return arr.cast(pa.int64()).to_pylist()
    return arr.to_pylist()


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    path = argv[1]
    wanted = set()
    if "--values" in argv:
        wanted = set(argv[argv.index("--values") + 1:])
    reader = RrdReader(path)
    recs = []
    for r in reader.recordings():
        recs.append({"application_id": str(getattr(r, "application_id", r)),
                     "recording_id": str(getattr(r, "recording_id", ""))})
    entities = {}
    values = {}
    for chunk in reader.stream().to_chunks():
        ep = str(chunk.entity_path).lstrip("/")
        e = entities.setdefault(ep, {"rows": 0, "static_rows": 0, "timelines": [], "components": []})
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if chunk.is_static:
            e["static_rows"] += chunk.num_rows
        else:
            e["rows"] += chunk.num_rows
        for name in names:
            field = batch.schema.field(name)
            md = {k.decode(): v.decode() for k, v in (field.metadata or {}).items()}
            kind = md.get("rerun:kind", md.get("rerun.kind", ""))
            if kind == "index" or name in ("sim_time", "step", "swing", "log_time", "log_tick"):
                if name not in e["timelines"] and not chunk.is_static and kind != "control":
                    e["timelines"].append(name)
            elif kind == "data" or ":" in name:
                if name not in e["components"]:
                    e["components"].append(name)
        if ep in wanted and not chunk.is_static:
            v = values.setdefault(ep, {"time": {}, "columns": {}})
            for name in names:
                if name in e["timelines"]:
                    v["time"].setdefault(name, []).extend(index_values(batch.column(name)))
                elif name in e["components"]:
                    v["columns"].setdefault(name, []).extend(batch.column(name).to_pylist())
    for ep, v in values.items():
        tl = sorted(v["time"].keys())
        key = "step" if "step" in v["time"] else ("swing" if "swing" in v["time"] else (tl[0] if tl else None))
        if key is not None:
            order = sorted(range(len(v["time"][key])), key=lambda i: v["time"][key][i])
            for name in list(v["time"]):
                v["time"][name] = [v["time"][name][i] for i in order]
            for name in list(v["columns"]):
                col = v["columns"][name]
                if len(col) == len(order):
                    v["columns"][name] = [col[i] for i in order]
    json.dump({"recordings": recs, "entities": entities, "values": values}, sys.stdout, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
