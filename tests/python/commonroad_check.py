"""The bench's CommonRoad models against CommonRoad's own (commonroad-vehicle-models 3.0.2).

  commonroad_check.py parameters CONFIG_DIR
      compares configs/vehicles/*.toml with CommonRoad's parameter sets, field by field;
  commonroad_check.py std VEHICLE_ID LOG_CSV STEP SUBSTEPS FINER
      replays a bench run of `commonroad_std` (steering_input = rate, drive_input =
      acceleration) through CommonRoad's `vehicle_dynamics_std`: the start state from the
      log's first row by CommonRoad's `init_std`, the inputs the log's `inputs.delta_dot`
      and `inputs.a`, each held over its step as the bench holds it. Integrated twice: with
      the bench's fixed-step RK4 (STEP / SUBSTEPS), which checks the equations, and with
      RK4 at a FINER times finer step (its error 1/FINER^4 of the bench's where the
      solution is smooth), which measures the bench's integration error.

Prints one JSON object; the test decides what passes.
"""

import json
import math
import sys
import tomllib
from pathlib import Path

from vehiclemodels.init_std import init_std
from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std
from vehiclemodels.vehicle_parameters import setup_vehicle_parameters

# The bench's state names, in CommonRoad's order.
STATES = ["X", "Y", "delta", "v", "psi", "gamma", "beta", "omega_f", "omega_r"]
FILES = {1: "ford_escort.toml", 2: "bmw_320i.toml", 3: "vw_vanagon.toml"}
# Config names that are not CommonRoad's top-level field names.
NESTED = {
    "steering_min": ("steering", "min"),
    "steering_max": ("steering", "max"),
    "steering_v_min": ("steering", "v_min"),
    "steering_v_max": ("steering", "v_max"),
    "kappa_dot_max": ("steering", "kappa_dot_max"),
    "kappa_dot_dot_max": ("steering", "kappa_dot_dot_max"),
    "v_min": ("longitudinal", "v_min"),
    "v_max": ("longitudinal", "v_max"),
    "v_switch": ("longitudinal", "v_switch"),
    "a_max": ("longitudinal", "a_max"),
    "j_max": ("longitudinal", "j_max"),
    "j_dot_max": ("longitudinal", "j_dot_max"),
}


def commonroad_value(p, key):
    if key in NESTED:
        group, field = NESTED[key]
        return getattr(getattr(p, group), field)
    if hasattr(p.tire, key) and not hasattr(p, key):
        return getattr(p.tire, key)
    return getattr(p, key)


def parameters(config_dir):
    """Every value of the bases against CommonRoad's, and every CommonRoad field present."""
    mismatches, checked = [], 0
    for vehicle_id, name in FILES.items():
        p = setup_vehicle_parameters(vehicle_id)
        with open(Path(config_dir) / name, "rb") as f:
            given = tomllib.load(f)["components"]["plant"]
        expected = set(NESTED)
        expected |= {k for k in vars(p) if k not in ("steering", "longitudinal", "tire", "trailer")}
        expected |= set(vars(p.tire))
        for key in sorted(expected - set(given)):
            mismatches.append(f"{name}: CommonRoad's '{key}' is missing")
        for key, value in given.items():
            if key == "kind":
                continue
            try:
                want = float(commonroad_value(p, key))
            except AttributeError:
                mismatches.append(f"{name}: '{key}' is not a CommonRoad parameter")
                continue
            checked += 1
            if float(value) != want:
                mismatches.append(f"{name}: '{key}' = {value}, CommonRoad has {want}")
    return {"checked": checked, "mismatches": mismatches}


def read_log(path):
    with open(path) as f:
        header = [h.split(" [")[0] for h in f.readline().strip().split(",")]
        rows = [[float(c) for c in line.split(",")] for line in f if line.strip()]
    return {name: [r[i] for r in rows] for i, name in enumerate(header)}


def rk4(x, u, p, h, n):
    dt = h / n
    f = lambda y: vehicle_dynamics_std(list(y), list(u), p)  # noqa: E731 (it mutates its x)
    for _ in range(n):
        k1 = f(x)
        k2 = f([a + dt / 2 * b for a, b in zip(x, k1)])
        k3 = f([a + dt / 2 * b for a, b in zip(x, k2)])
        k4 = f([a + dt * b for a, b in zip(x, k3)])
        x = [a + dt / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
    return x


def std(vehicle_id, log_path, step, substeps, finer):
    p = setup_vehicle_parameters(vehicle_id)
    log = read_log(log_path)
    bench = [log["plant." + s] for s in STATES]
    rows = len(bench[0])
    core = [bench[i][0] for i in range(7)]
    x_fixed = init_std(core, p)
    x_fine = list(x_fixed)
    inputs = list(zip(log["inputs.delta_dot"], log["inputs.acceleration"]))
    fixed = {s: 0.0 for s in STATES}
    # Bench against the finer solution: what its step costs.
    bench_vs_fine = {s: 0.0 for s in STATES}
    for k in range(rows):
        for i, s in enumerate(STATES):
            fixed[s] = max(fixed[s], abs(bench[i][k] - x_fixed[i]))
            bench_vs_fine[s] = max(bench_vs_fine[s], abs(bench[i][k] - x_fine[i]))
        if k + 1 < rows:
            x_fixed = rk4(x_fixed, inputs[k], p, step, substeps)
            x_fine = rk4(x_fine, inputs[k], p, step, substeps * finer)
    finite = all(math.isfinite(v) for v in x_fixed + x_fine)
    return {
        "rows": rows,
        "finite": finite,
        "fixed_step": fixed,
        "fine_step": bench_vs_fine,
        "end": {s: bench[i][-1] for i, s in enumerate(STATES)},
    }


def main(argv):
    if len(argv) >= 2 and argv[1] == "parameters":
        print(json.dumps(parameters(argv[2])))
    elif len(argv) == 7 and argv[1] == "std":
        print(json.dumps(std(int(argv[2]), argv[3], float(argv[4]), int(argv[5]), int(argv[6]))))
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv)
