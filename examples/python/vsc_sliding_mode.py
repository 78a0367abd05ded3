#!/usr/bin/env python3
"""HW4's vehicle stability control in Python: the sliding-mode yaw moment controller of
`controllers/src/sliding_mode.rs` (`sliding_mode_yaw`), the same formulas in the same
order of operations, as an external simbench component (docs/PROTOCOL.md).

    gamma_des = sat(v_x delta_f / (L + K_us v_x^2), +-mu g / v_x)
    s1 = gamma - gamma_des,   s2 = (gamma - gamma_des) + rho beta   (rho < 0)
    M_z = sat_M(M_z_eq - I_z K sat(s / Phi)),  |M_z| <= M_z_max

The equivalent control M_z_eq cancels the tire yaw moment the HW3 model predicts at the
measured state and friction (`nonlinear`: arctan tires with the static load split and the
self-aligning moment table, bilinear in slip angle and load), or the linear single track's
(`linear`). Configs: configs/python/hw4_s1_python.toml, configs/python/hw4_s2_python.toml.
"""

import bisect
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from simbench_component import Component, ComponentError, main  # noqa: E402

STANDARD_GRAVITY = 9.80665
MODE_OFF, MODE_REACHING, MODE_BOUNDARY_LAYER = 0.0, 1.0, 2.0


def _real(name, unit, description, start=None, optional=False, tunable=None):
    """A real parameter; `tunable=(low, high)`: an override may set it between steps,
    within that range (the built-in's)."""
    v = {"name": name, "causality": "parameter", "type": "real", "unit": unit}
    if start is not None:
        v["start"] = start
    if optional:
        v["optional"] = True
    if tunable is not None:
        v["range"] = list(tunable)
        v["tunable"] = True
    v["description"] = description
    return v


DESCRIPTION = {
    "protocol": 3,
    "kind": "vsc_sliding_mode",
    "role": "controller",
    "timing": "discrete",
    "summary": "HW4 sliding-mode yaw moment control in Python (the formulas of sliding_mode_yaw)",
    "variables": [
        _real("m", "kg", "vehicle mass"),
        _real("I_z", "kg*m^2", "yaw moment of inertia"),
        _real("L", "m", "wheelbase"),
        _real("l_f", "m", "CoG to front axle (l_r = L - l_f)", optional=True),
        _real("C_f", "N/rad", "cornering stiffness of one front tire"),
        _real("C_r", "N/rad", "cornering stiffness of one rear tire"),
        _real("m_front", "kg", "front axle load, locates the CoG when l_f is not given", optional=True),
        {
            "name": "sat_table",
            "causality": "parameter",
            "type": "file",
            "description": "self-aligning moment of one tire [N*m], CSV: rows alpha_deg, columns fz_<N>",
        },
        _real("v_x", "m/s", "vehicle speed (constant)"),
        {
            "name": "surface",
            "causality": "parameter",
            "type": "choice",
            "choices": ["s1", "s2"],
            "start": "s1",
            "description": "sliding surface: s1 = γ − γ_des, s2 = (γ − γ_des) + ρβ",
        },
        {
            "name": "equivalent_control",
            "causality": "parameter",
            "type": "choice",
            "choices": ["nonlinear", "linear"],
            "start": "nonlinear",
            "description": "model whose tire yaw moment M_z_eq cancels: the HW3 tires or the linear single track",
        },
        # Tunable as the built-in's, with its ranges.
        _real("K", "rad/s^2", "sliding gain", start=2.0, tunable=(0.0, 1e4)),
        _real("Phi", "rad/s", "boundary layer width", start=0.05, tunable=(1e-6, 100.0)),
        _real("rho", "1/s", "body slip weight of s2 (negative)", start=-2.0, tunable=(-1e3, 0.0)),
        _real("M_z_max", "N*m", "yaw moment limit", start=10000.0, tunable=(0.0, 1e6)),
        {
            "name": "enabled",
            "causality": "parameter",
            "type": "boolean",
            "start": True,
            "description": "false: M_z = 0 and mode 0 (s still reported)",
        },
        {"name": "beta", "causality": "input", "unit": "rad", "description": "measured body slip angle"},
        {"name": "gamma", "causality": "input", "unit": "rad/s", "description": "measured yaw rate"},
        {"name": "delta_f", "causality": "input", "unit": "rad", "description": "driver's front road-wheel angle"},
        {"name": "mu", "causality": "input", "unit": "1", "description": "tire-road friction estimate"},
        {"name": "M_z", "causality": "output", "unit": "N*m", "description": "yaw moment command"},
        {"name": "mode", "causality": "output", "unit": "1", "description": "0 off, 1 reaching (|s| > Phi), 2 boundary layer"},
        {"name": "s", "causality": "output", "unit": "rad/s", "description": "sliding variable"},
        {"name": "gamma_des", "causality": "output", "unit": "rad/s", "description": "desired yaw rate"},
        {"name": "M_z_eq", "causality": "output", "unit": "N*m", "description": "equivalent control"},
    ],
}


def arctan_lateral_force(c, mu, f_z, alpha):
    """F_y = (2/pi) mu F_z atan(pi/(2 mu F_z) C alpha) of one tire (plant/src/tire.rs)."""
    peak = mu * f_z
    if peak <= 0.0 or math.isnan(peak):
        return 0.0
    return 2.0 / math.pi * mu * f_z * math.atan(math.pi / (2.0 * mu * f_z) * c * alpha)


def _locate(bps, x):
    """The cell holding x and its weight, clamped to the ends (plant/src/lookup.rs)."""
    n = len(bps)
    if x <= bps[0]:
        return 0, 0, 0.0
    if x >= bps[n - 1]:
        return n - 1, n - 1, 0.0
    i = bisect.bisect_right(bps, x)
    return i - 1, i, (x - bps[i - 1]) / (bps[i] - bps[i - 1])


class AligningMomentTable:
    """M_z(alpha, F_z) of one tire: bilinear inside the table, held at its edges."""

    def __init__(self, path):
        rows, loads = [], None
        with open(path, encoding="utf-8") as f:
            for number, line in enumerate(f, start=1):
                line = line.strip()
                if not line or line.startswith("#"):
                    continue
                cells = [c.strip() for c in line.split(",")]
                if loads is None:
                    if cells[0] != "alpha_deg" or not all(c.startswith("fz_") for c in cells[1:]):
                        raise ComponentError(f"{path}:{number}: the header must be alpha_deg,fz_<N>,...")
                    loads = [float(c[3:]) for c in cells[1:]]
                    continue
                values = [float(c) for c in cells]
                if len(values) != len(loads) + 1 or not all(math.isfinite(v) for v in values):
                    raise ComponentError(f"{path}:{number}: {len(values)} cells, {len(loads) + 1} expected")
                rows.append(values)
        if loads is None or not rows:
            raise ComponentError(f"{path}: the table has no header or no rows")
        # Slip angles in rad, converted once as the Rust model does (x * (pi / 180)).
        per_degree = math.pi / 180.0
        self.alphas = [r[0] * per_degree for r in rows]
        self.loads = loads
        self.z = [r[1:] for r in rows]
        for axis in (self.alphas, self.loads):
            if any(b <= a for a, b in zip(axis, axis[1:])):
                raise ComponentError(f"{path}: breakpoints must increase strictly")

    def eval(self, alpha, f_z):
        if math.isnan(alpha) or math.isnan(f_z):
            return math.nan
        i0, i1, t = _locate(self.alphas, alpha)
        j0, j1, u = _locate(self.loads, f_z)
        lower = (1.0 - u) * self.z[i0][j0] + u * self.z[i0][j1]
        upper = (1.0 - u) * self.z[i1][j0] + u * self.z[i1][j1]
        return (1.0 - t) * lower + t * upper


def _sat(x):
    """x clamped to [-1, 1] (f64::clamp)."""
    if x < -1.0:
        return -1.0
    if x > 1.0:
        return 1.0
    return x


def _positive(p, name):
    x = float(p[name])
    if not (math.isfinite(x) and x > 0.0):
        raise ComponentError(f"parameter '{name}' must be > 0, got {x}")
    return x


class SlidingModeYaw(Component):
    def describe(self):
        return DESCRIPTION

    def set_parameters(self, p):
        try:
            self.m = _positive(p, "m")
            self.i_z = _positive(p, "I_z")
            self.l = _positive(p, "L")
            self.c_f = _positive(p, "C_f")
            self.c_r = _positive(p, "C_r")
            self.v_x = _positive(p, "v_x")
            self.phi = _positive(p, "Phi")
            self.m_z_max = _positive(p, "M_z_max")
            self.k = float(p["K"])
            self.rho = float(p["rho"])
            self.surface = p["surface"]
            self.equivalent = p["equivalent_control"]
            self.enabled = bool(p["enabled"])
            table = p["sat_table"]
        except KeyError as e:
            raise ComponentError(f"parameter {e} is missing") from None
        if not (math.isfinite(self.k) and self.k >= 0.0):
            raise ComponentError(f"parameter 'K' must be >= 0, got {self.k}")
        if not math.isfinite(self.rho):
            raise ComponentError(f"parameter 'rho' must be finite, got {self.rho}")
        if "l_f" in p:
            self.l_f = float(p["l_f"])
        elif "m_front" in p:
            self.l_f = self.l * (self.m - float(p["m_front"])) / self.m
        else:
            raise ComponentError("set either 'l_f' or 'm_front' (the front axle load)")
        if not (self.l_f > 0.0 and self.l_f < self.l):
            raise ComponentError(f"l_f = {self.l_f} m must lie inside the wheelbase (0, {self.l} m)")
        self.aligning = AligningMomentTable(table)
        weight = self.m * STANDARD_GRAVITY
        self.f_zf = weight * self.l_r() / self.l / 2.0
        self.f_zr = weight * self.l_f / self.l / 2.0
        if self.surface == "s2" and self.rho >= 0.0:
            raise ComponentError(f"surface s2 needs rho < 0, got {self.rho}")
        if self.l + self.understeer_gradient() * self.v_x * self.v_x <= 0.0:
            raise ComponentError(
                f"v_x = {self.v_x} m/s is above the critical speed: the reference model has no steady state"
            )

    def set_tunable(self, name, value):
        """K, Phi, rho or M_z_max between steps, checked as set_parameters checks them;
        the state (there is none besides the parameters) stays."""
        x = float(value)
        if name == "K":
            if not (math.isfinite(x) and x >= 0.0):
                raise ComponentError(f"parameter 'K' must be >= 0, got {x}")
            self.k = x
        elif name in ("Phi", "M_z_max"):
            x = _positive({name: x}, name)
            if name == "Phi":
                self.phi = x
            else:
                self.m_z_max = x
        elif name == "rho":
            if not math.isfinite(x):
                raise ComponentError(f"parameter 'rho' must be finite, got {x}")
            if self.surface == "s2" and x >= 0.0:
                raise ComponentError(f"surface s2 needs rho < 0, got {x}")
            self.rho = x
        else:
            super().set_tunable(name, value)

    def l_r(self):
        return self.l - self.l_f

    def understeer_gradient(self):
        return self.m / self.l * (self.l_r() / (2.0 * self.c_f) - self.l_f / (2.0 * self.c_r))

    def desired_yaw_rate(self, delta_f, mu):
        v_x = self.v_x
        linear = v_x * delta_f / (self.l + self.understeer_gradient() * v_x * v_x)
        limit = max(mu * STANDARD_GRAVITY / v_x, 0.0)
        return min(max(linear, -limit), limit)

    def tires(self, beta, gamma, delta_f, mu):
        v_x = self.v_x
        alpha_f = delta_f - beta - self.l_f * gamma / v_x
        alpha_r = -beta + self.l_r() * gamma / v_x
        f_yf = arctan_lateral_force(self.c_f, mu, self.f_zf, alpha_f)
        f_yr = arctan_lateral_force(self.c_r, mu, self.f_zr, alpha_r)
        m_z_tires = 2.0 * self.aligning.eval(alpha_f, self.f_zf) + 2.0 * self.aligning.eval(
            alpha_r, self.f_zr
        )
        return f_yf, f_yr, m_z_tires

    def equivalent_control(self, beta, gamma, delta_f, mu):
        v_x, i_z = self.v_x, self.i_z
        if self.equivalent == "nonlinear":
            f_yf, f_yr, m_z_tires = self.tires(beta, gamma, delta_f, mu)
            cancel = -(2.0 * self.l_f * f_yf - 2.0 * self.l_r() * f_yr + m_z_tires)
            if self.surface == "s1":
                return cancel
            beta_dot = (2.0 * f_yf + 2.0 * f_yr) / (self.m * v_x) - gamma
            return cancel - i_z * self.rho * beta_dot
        m, l_f, l_r, c_f, c_r = self.m, self.l_f, self.l_r(), self.c_f, self.c_r
        a00 = -2.0 * (c_f + c_r) / (m * v_x)
        a01 = -1.0 - 2.0 * (l_f * c_f - l_r * c_r) / (m * v_x * v_x)
        a10 = -2.0 * (l_f * c_f - l_r * c_r) / i_z
        a11 = -2.0 * (l_f * l_f * c_f + l_r * l_r * c_r) / (i_z * v_x)
        b0 = 2.0 * c_f / (m * v_x)
        b1 = 2.0 * l_f * c_f / i_z
        if self.surface == "s1":
            return -i_z * (a10 * beta + a11 * gamma + b1 * delta_f)
        rho = self.rho
        return (
            -i_z * (rho * a00 + a10) * beta
            - i_z * (rho * a01 + a11) * gamma
            - i_z * (rho * b0 + b1) * delta_f
        )

    def do_step(self, t, h, inputs):
        beta, gamma, delta_f, mu = inputs
        if not (math.isfinite(beta) and math.isfinite(gamma) and math.isfinite(delta_f)):
            raise ComponentError(
                f"inputs must be finite: beta = {beta}, gamma = {gamma}, delta_f = {delta_f}"
            )
        if not (math.isfinite(mu) and mu >= 0.0):
            raise ComponentError(f"input mu must be finite and >= 0, got {mu}")
        gamma_des = self.desired_yaw_rate(delta_f, mu)
        if self.surface == "s1":
            s = gamma - gamma_des
        else:
            s = (gamma - gamma_des) + self.rho * beta
        m_z_eq = self.equivalent_control(beta, gamma, delta_f, mu)
        if self.enabled:
            wanted = m_z_eq - self.i_z * self.k * _sat(s / self.phi)
            mode = MODE_REACHING if abs(s) > self.phi else MODE_BOUNDARY_LAYER
            m_z = min(max(wanted, -self.m_z_max), self.m_z_max)
        else:
            m_z, mode = 0.0, MODE_OFF
        return [m_z, mode, s, gamma_des, m_z_eq]


if __name__ == "__main__":
    sys.exit(main(SlidingModeYaw()))
