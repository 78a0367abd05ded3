"""Simulates an FMU as Model Exchange with FMPy, for tests/fmu_model_exchange.rs.

    python fmu_me_simulate.py FMU RESULT.csv STOP_TIME OUTPUT_INTERVAL SOLVER RTOL

SOLVER is FMPy's ("CVode" or "Euler"). RESULT.csv gets a time column and one column per
variable FMPy records (its outputs), as shortest round-trip decimals; at an event FMPy
records a row before and a row after it, with the same time.
"""

import sys

from fmpy import simulate_fmu


def main():
    fmu, result, stop, interval, solver, rtol = sys.argv[1:7]
    rows = simulate_fmu(
        fmu,
        fmi_type="ModelExchange",
        solver=solver,
        relative_tolerance=float(rtol),
        stop_time=float(stop),
        output_interval=float(interval),
    )
    names = rows.dtype.names
    with open(result, "w") as f:
        f.write(",".join(names) + "\n")
        for row in rows:
            f.write(",".join(repr(float(row[name])) for name in names) + "\n")


if __name__ == "__main__":
    main()
