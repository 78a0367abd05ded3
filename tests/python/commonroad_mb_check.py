"""Replays a bench run of the `commonroad_mb` plant through CommonRoad's own
`vehicle_dynamics_mb` (commonroad-vehicle-models 3.0.2) and prints, as JSON, how far the
bench's states are from it.

The inputs are read from the run's log.csv (the columns that fed the plant), held over each
communication step as the bench holds them. Two solutions of CommonRoad's equations:

* `same_step`: classic RK4 at the bench's step and sub-steps, the bench's integrator, so any
  difference beyond rounding is a difference in the equations;
* `reference`: RK4 at a step `reference_substeps` times finer, a high-accuracy solution of
  the same held-input problem, so the difference is the bench's integration error.

Usage: commonroad_mb_check.py LOG.csv --vehicle 2 --steering angle|rate --step H
       [--substeps N] [--reference-substeps M] [--plant plant]
       [--input NAME=COLUMN ...] [--init v_0=..,beta_0=..,yaw_rate_0=..,delta_0=..]
"""

import argparse
import csv
import json
import math
import sys

from vehiclemodels.init_mb import init_mb
from vehiclemodels.parameters_vehicle1 import parameters_vehicle1
from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
from vehiclemodels.parameters_vehicle3 import parameters_vehicle3
from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb

# The bench's output names of the states they show (CommonRoad's x1 ... x27, zero-based).
STATES = {
    "X": 0, "Y": 1, "delta": 2, "v_x": 3, "psi": 4, "gamma": 5, "phi": 6, "phi_dot": 7,
    "theta": 8, "theta_dot": 9, "v_y": 10, "z": 11,
    "omega_LF": 23, "omega_RF": 24, "omega_LR": 25, "omega_RR": 26,
}
INPUTS = ["delta_f", "delta_f_dot", "a_cmd", "T_b_LF", "T_b_RF", "T_b_LR", "T_b_RR"]
# CommonRoad's wheel order and the bench's brake-torque inputs.
WHEEL_STATE = {"T_b_LF": 23, "T_b_RF": 24, "T_b_LR": 25, "T_b_RR": 26}


def derivative(x, u, p, steering):
    """CommonRoad's right-hand side plus the bench's brake torques on the wheels."""
    rate = u["delta_f_dot"] if steering == "rate" else 0.0
    # vehicle_dynamics_mb writes into x (negative wheel speeds): give it a copy.
    f = vehicle_dynamics_mb(list(x), [rate, u["a_cmd"]], p)
    for name, i in WHEEL_STATE.items():
        # CommonRoad freezes a wheel whose speed is negative; the torque is added otherwise.
        if x[i] >= 0.0:
            f[i] -= u[name] / p.I_y_w
    return f


def rk4(x, u, p, steering, h):
    k1 = derivative(x, u, p, steering)
    k2 = derivative([a + h / 2 * b for a, b in zip(x, k1)], u, p, steering)
    k3 = derivative([a + h / 2 * b for a, b in zip(x, k2)], u, p, steering)
    k4 = derivative([a + h * b for a, b in zip(x, k3)], u, p, steering)
    return [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]


def step(x, u, p, steering, h, n):
    if steering == "angle":
        # The bench's angle steering: the input is the steering state, within the limits.
        x = list(x)
        x[2] = min(max(u["delta_f"], p.steering.min), p.steering.max)
    for _ in range(n):
        x = rk4(x, u, p, steering, h / n)
    return x


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("log")
    ap.add_argument("--vehicle", type=int, default=2)
    ap.add_argument("--steering", choices=["angle", "rate"], default="angle")
    ap.add_argument("--step", type=float, required=True)
    ap.add_argument("--substeps", type=int, default=1)
    ap.add_argument("--reference-substeps", type=int, default=8)
    ap.add_argument("--plant", default="plant")
    ap.add_argument("--input", action="append", default=[], help="NAME=COLUMN")
    ap.add_argument("--init", default="", help="v_0=..,beta_0=..,yaw_rate_0=..,delta_0=..")
    args = ap.parse_args()

    p = {1: parameters_vehicle1, 2: parameters_vehicle2, 3: parameters_vehicle3}[args.vehicle]()
    init = {"v_0": 0.0, "beta_0": 0.0, "yaw_rate_0": 0.0, "delta_0": 0.0}
    for item in filter(None, args.init.split(",")):
        k, v = item.split("=")
        if k not in init:
            sys.exit(f"unknown initial value '{k}'")
        init[k] = float(v)
    columns = dict(item.split("=", 1) for item in args.input)
    for name in columns:
        if name not in INPUTS:
            sys.exit(f"unknown input '{name}', expected one of {INPUTS}")

    with open(args.log, newline="") as f:
        reader = csv.reader(f)
        header = [h.split(" [")[0] for h in next(reader)]
        rows = [[float(v) for v in row] for row in reader]
    index = {h: i for i, h in enumerate(header)}
    missing = [c for c in list(columns.values()) + [f"{args.plant}.{s}" for s in STATES] if c not in index]
    if missing:
        sys.exit(f"log {args.log} lacks the columns {missing}")

    x0 = init_mb([0.0, 0.0, init["delta_0"], init["v_0"], 0.0, init["yaw_rate_0"], init["beta_0"]], p)
    same, ref = list(x0), list(x0)
    errors = {"same_step": {s: 0.0 for s in STATES}, "reference": {s: 0.0 for s in STATES}}
    peak = {s: 0.0 for s in STATES}
    worst_time = {"same_step": {s: 0.0 for s in STATES}, "reference": {s: 0.0 for s in STATES}}
    for k, row in enumerate(rows):
        u = {name: row[index[columns[name]]] if name in columns else 0.0 for name in INPUTS}
        if k > 0:
            for label, x in (("same_step", same), ("reference", ref)):
                for s, i in STATES.items():
                    bench = row[index[f"{args.plant}.{s}"]]
                    e = abs(bench - x[i])
                    if e > errors[label][s]:
                        errors[label][s] = e
                        worst_time[label][s] = row[0]
            for s, i in STATES.items():
                peak[s] = max(peak[s], abs(same[i]))
        if k + 1 < len(rows):
            h = rows[k + 1][0] - row[0]
            # The plant steps from this row's state with this row's inputs held.
            same = step(same, u, p, args.steering, h, args.substeps)
            ref = step(ref, u, p, args.steering, h, args.substeps * args.reference_substeps)
            if not all(math.isfinite(v) for v in same + ref):
                sys.exit(f"CommonRoad's solution is not finite at t = {rows[k + 1][0]}")
    json.dump({"errors": errors, "at": worst_time, "peak": peak, "rows": len(rows)}, sys.stdout, indent=1)


if __name__ == "__main__":
    main()
