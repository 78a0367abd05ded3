"""Reads a run's log.mf4 with asammdf and compares each data group with its CSV (given in
data-group order): the same channels, units, time master and values bit for bit (raw).
Warnings of asammdf are errors. Prints, as JSON, what the test checks further: the header's
common properties, each channel's comment, and each enumerated channel's text values.

    python mdf4_groups_check.py RUN_DIR log.csv log-NAME.csv ...
"""

import csv
import json
import struct
import sys
import warnings

warnings.simplefilter("error")

import asammdf  # noqa: E402


def same(a, b):
    return len(a) == len(b) and all(
        (x != x and y != y) or struct.pack("<d", x) == struct.pack("<d", y)
        for x, y in zip(a, b)
    )


def main(run_dir, files):
    mdf = asammdf.MDF(f"{run_dir}/log.mf4")
    if len(mdf.groups) != len(files):
        sys.exit(f"{len(mdf.groups)} data groups, {len(files)} logs")
    out = {"properties": mdf.header._common_properties, "groups": []}
    for i, file in enumerate(files):
        with open(f"{run_dir}/{file}", newline="") as f:
            rows = list(csv.reader(f))
        header, body = rows[0], rows[1:]
        columns = [(c.rsplit(" [", 1)[0], c.rsplit(" [", 1)[1][:-1]) for c in header]
        values = [[float(r[k]) for r in body] for k in range(len(columns))]
        group = mdf.groups[i]
        names = [c.name for c in group.channels]
        if names != [n for n, _ in columns]:
            sys.exit(f"group {i}: channels {names} != {[n for n, _ in columns]}")
        if group.channel_group.acq_name != file:
            sys.exit(f"group {i}: acquisition name {group.channel_group.acq_name}")
        if not same(mdf.get_master(i).tolist(), values[0]):
            sys.exit(f"group {i}: the time channel differs")
        comments, texts = {}, {}
        for k, (name, unit) in enumerate(columns[1:], start=1):
            raw = mdf.get(name, group=i, index=k, raw=True)
            if raw.unit != unit:
                sys.exit(f"{file} {name}: unit '{raw.unit}' != '{unit}'")
            if not same(raw.samples.tolist(), values[k]):
                sys.exit(f"{file} {name}: the values differ")
            comments[name] = raw.comment
            shown = mdf.get(name, group=i, index=k)
            if shown.samples.dtype.kind == "S":
                pairs = {(v, t.decode()) for v, t in zip(values[k], shown.samples)}
                texts[name] = sorted([v, t] for v, t in pairs)
        out["groups"].append(
            {"file": file, "rows": len(body), "comments": comments, "texts": texts}
        )
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
