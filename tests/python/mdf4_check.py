"""Reads a run's log.mf4 with asammdf and compares it with its log.csv, channel by channel:
the same channels in the same order, the same units, time as the master channel, and every
value bit for bit (NaN where the CSV has NaN). Warnings of asammdf are errors. Prints one
line per channel; exits 1 on the first difference.

    python mdf4_check.py RUN_DIR
"""

import csv
import struct
import sys
import warnings

warnings.simplefilter("error")

import asammdf  # noqa: E402
import numpy as np  # noqa: E402


def bits(values):
    return [struct.pack("<d", v) for v in values]


def same(a, b):
    return all(
        (x != x and y != y) or struct.pack("<d", x) == struct.pack("<d", y)
        for x, y in zip(a, b)
    ) and len(a) == len(b)


def main(run_dir):
    with open(f"{run_dir}/log.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    columns = []
    for cell in header:
        name, unit = cell.rsplit(" [", 1)
        columns.append((name, unit[:-1]))
    values = [[float(r[k]) for r in body] for k in range(len(columns))]
    mdf = asammdf.MDF(f"{run_dir}/log.mf4")
    if str(mdf.version) != "4.10":
        sys.exit(f"version {mdf.version}")
    names = [c.name for g in mdf.groups for c in g.channels]
    if names != [n for n, _ in columns]:
        sys.exit(f"channels {names} != {[n for n, _ in columns]}")
    time = mdf.get_master(0).tolist()
    if not same(time, values[0]):
        sys.exit("the time channel differs")
    print(f"time [s]: {len(time)} samples")
    for k, (name, unit) in enumerate(columns[1:], start=1):
        signal = mdf.get(name, raw=True)
        if signal.unit != unit:
            sys.exit(f"{name}: unit '{signal.unit}' != '{unit}'")
        if not same(signal.samples.tolist(), values[k]):
            sys.exit(f"{name}: the values differ")
        if not same(signal.timestamps.tolist(), values[0]):
            sys.exit(f"{name}: the timestamps differ")
        if signal.samples.dtype != np.float64:
            sys.exit(f"{name}: {signal.samples.dtype}")
        print(f"{name} [{unit}]: equal")
    print("ok")


if __name__ == "__main__":
    main(sys.argv[1])
