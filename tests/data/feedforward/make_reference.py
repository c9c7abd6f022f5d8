#!/usr/bin/env python3
"""Independent reference data for flexarm's feedforward corrections, servo-loop simulation and
metrics (issue 3; the Simulation acceptance of issue 2).

Run by hand from the repository root:  /work/pyenv/bin/python tests/data/feedforward/make_reference.py
Writes tests/data/feedforward/{reference.csv, full_correction.csv, metrics.json}.

Independence from the Rust code:
* Profiles are built here from their defining formulas as numpy polynomials per piece; their
  derivatives are exact polynomial derivatives (no finite differences).
* The full correction is computed the paper's way (Eqs. 15-16), not by the Rust series form:
  the ideal servo motion x_f solves Eq. 15, c x_f' = m y'' + c y' + k y - k x_f with y = y_c,
  integrated by scipy's solve_ivp; then x_f' comes from Eq. 15, x_f'' from its derivative
  c x_f'' = m y''' + c y'' + k y' - k x_f', and y_cor = x_f''/w_d^2 + (2 z_d/w_d) x_f' + x_f (Eq. 16).
* The plant is Eq. 4 (servo) and Eq. 9 (arm) written out here, driven by y_cor, integrated in
  the same solve_ivp call (state [x_f, x, x', y, y']), with rtol 1e-12, atol 1e-14, DOP853,
  restarted at every breakpoint of the profile so that the right-hand side is smooth on each
  integration segment (the corrected command may jump at a breakpoint).
* The metrics are computed here from the reference trajectory on the 1 ms grid, following the
  definitions in docs/metrics.md.
"""
import json
import sys

import numpy as np
import scipy
from numpy.polynomial import Polynomial as P
from scipy.integrate import solve_ivp

DEG = np.pi / 180.0
RTOL, ATOL = 1e-12, 1e-14


def table(mass=0.60, stiffness=33.0, zeta_a=0.01, tau=0.005, gain=3.40):
    return dict(m=mass, k=stiffness, za=zeta_a, tau=tau, G=gain)


def pieces(kind, D, T, A=None):
    """[(t_start, t_end, Polynomial in absolute t)], plus the final rest value."""
    if kind == "quadratic_spline":
        ta = 0.5 * (T - np.sqrt(T * T - 4 * abs(D) / A))
        a = A * np.sign(D)
        acc = P([0, 0, 0.5 * a])
        x1 = 0.5 * a * ta * ta
        v = a * ta
        cruise = P([x1 - v * ta, v])
        # decel: D - a/2 (T - t)^2
        dec = P([D - 0.5 * a * T * T, a * T, -0.5 * a])
        return [(0.0, ta, acc), (ta, T - ta, cruise), (T - ta, T, dec)]
    s = P([0, 1.0 / T])
    if kind == "quintic":  # Eq. 14
        y = D * (10 * s**3 - 15 * s**4 + 6 * s**5)
    elif kind == "septic":
        y = D * (35 * s**4 - 84 * s**5 + 70 * s**6 - 20 * s**7)
    else:
        raise ValueError(kind)
    return [(0.0, T, y)]


CASES = [
    # name, profile, correction, design-model overrides
    ("fig04_spline_none", ("quadratic_spline", 45.0, 1.75, 120.0), "none", {}),
    ("fig06_spline_simple", ("quadratic_spline", 45.0, 1.75, 120.0), "simple", {}),
    ("fig07_quintic_none", ("quintic", 45.0, 1.75, None), "none", {}),
    ("fig07_quintic_simple", ("quintic", 45.0, 1.75, None), "simple", {}),
    ("fig08_quintic_full", ("quintic", 45.0, 1.75, None), "full", {}),
    ("septic_full", ("septic", 45.0, 1.75, None), "full", {}),
    ("septic_none", ("septic", 45.0, 1.75, None), "none", {}),
    # design model 10 % heavier than the plant: the correction's sensitivity to model error
    ("quintic_full_design_mass_0p66", ("quintic", 45.0, 1.75, None), "full", {"mass": 0.66}),
]
DURATION, STEP, BAND = 5.0, 0.001, 0.5 * DEG


def simulate(profile, correction, design):
    kind, dist_deg, T, acc_deg = profile
    D = dist_deg * DEG
    A = None if acc_deg is None else acc_deg * DEG
    plant = table()
    dm = table(**design)
    segs = pieces(kind, D, T, A)
    segs.append((T, DURATION, P([D])))

    m, k = dm["m"], dm["k"]
    c = 2 * dm["za"] * np.sqrt(k * m)  # Eq. 9 (corrected: c = 2 zeta sqrt(km))
    wd2 = dm["G"] / dm["tau"]
    two_zd_over_wd = 1.0 / dm["G"]  # 2 zeta_d/omega_d = 1/G
    # plant
    Gp, taup = plant["G"], plant["tau"]
    wa = np.sqrt(plant["k"] / plant["m"])
    za = plant["za"]

    tgrid = np.round(np.arange(0, int(round(DURATION / STEP)) + 1) * STEP, 12)
    out = {key: np.zeros_like(tgrid) for key in ("cmd", "cor", "servo", "arm")}
    state = np.zeros(5)

    def ycor_of(t, xf, poly):
        d = [poly.deriv(i)(t) if i else poly(t) for i in range(4)]
        if correction == "none":
            return d[0]
        if correction == "simple":
            return d[0] + (m / k) * d[2]  # Eq. 13
        # Eqs. 15-16
        xdot = (m * d[2] + c * d[1] + k * d[0] - k * xf) / c
        xddot = (m * d[3] + c * d[2] + k * d[1] - k * xdot) / c
        return xddot / wd2 + two_zd_over_wd * xdot + xf

    for (t0, t1, poly) in segs:
        if t1 <= t0:
            continue

        def rhs(t, z, poly=poly):
            xf, x, xd, y, yd = z
            d = [poly.deriv(i)(t) if i else poly(t) for i in range(3)]
            dxf = (m * d[2] + c * d[1] + k * d[0] - k * xf) / c if correction == "full" else 0.0
            u = ycor_of(t, xf, poly)
            # Eq. 4: x'' + 2 z_d w_d x' + w_d^2 x = w_d^2 u, i.e. tau x'' + x' = G (u - x)
            xdd = (Gp * (u - x) - xd) / taup
            # Eq. 9: m y'' + c y' + k y = c x' + k x
            ydd = wa * wa * (x - y) + 2 * za * wa * (xd - yd)
            return [dxf, xd, xdd, yd, ydd]

        mask = (tgrid >= t0 - 1e-12) & (tgrid <= t1 + 1e-12)
        sol = solve_ivp(rhs, (t0, t1), state, method="DOP853", rtol=RTOL, atol=ATOL,
                        dense_output=True)
        assert sol.success, sol.message
        ts = tgrid[mask]
        zs = sol.sol(ts)
        # right-hand limits at a breakpoint: samples at t0 take this segment's values
        first = ts >= t0 - 1e-12
        later = ~((ts >= t1 - 1e-12) & (t1 < DURATION))  # t1 belongs to the next segment
        sel = first & later
        idx = np.nonzero(mask)[0][sel]
        out["cmd"][idx] = poly(ts[sel])
        out["cor"][idx] = [ycor_of(t, zs[0, j], poly) for j, t in enumerate(ts) if sel[j]]
        out["servo"][idx] = zs[1, sel]
        out["arm"][idx] = zs[3, sel]
        state = sol.y[:, -1]
    return tgrid, out, dict(D=D, T=T, kind=kind, ta=None if A is None else segs[0][1])


def fine_correction(profile, design, windows, step):
    """y_cor(t) of the full correction (Eqs. 15-16) on fine grids inside `windows`, right-hand
    limits at breakpoints, from a 1-state solve_ivp of Eq. 15 restarted at each breakpoint."""
    kind, dist_deg, T, _ = profile
    D = dist_deg * DEG
    dm = table(**design)
    m, k = dm["m"], dm["k"]
    c = 2 * dm["za"] * np.sqrt(k * m)
    wd2 = dm["G"] / dm["tau"]
    segs = pieces(kind, D, T) + [(T, DURATION, P([D]))]
    times = np.unique(np.concatenate([np.round(np.arange(a, b + step / 2, step), 12)
                                      for a, b in windows]))
    vals = np.full_like(times, np.nan)
    xf0 = 0.0
    for (t0, t1, poly) in segs:
        d = [poly.deriv(i) if i else poly for i in range(4)]
        sol = solve_ivp(lambda t, z: [(m * d[2](t) + c * d[1](t) + k * d[0](t) - k * z[0]) / c],
                        (t0, t1), [xf0], method="DOP853", rtol=RTOL, atol=ATOL, dense_output=True)
        sel = (times >= t0 - 1e-12) & ((times < t1 - 1e-12) | (t1 >= DURATION))
        ts = times[sel]
        xf = sol.sol(ts)[0]
        xd = (m * d[2](ts) + c * d[1](ts) + k * d[0](ts) - k * xf) / c
        xdd = (m * d[3](ts) + c * d[2](ts) + k * d[1](ts) - k * xd) / c
        vals[sel] = xdd / wd2 + xd / dm["G"] + xf
        xf0 = sol.y[0, -1]
    return times, vals


def interp_cross(t0, t1, e0, e1, band):
    return t0 + (t1 - t0) * (e0 - band) / (e0 - e1)


def metrics(t, r, info):
    D, T, kind = info["D"], info["T"], info["kind"]
    sg = 1.0 if D >= 0 else -1.0
    y, x, yc, ycor = r["arm"], r["servo"], r["cmd"], r["cor"]
    tol = 1e-6 * STEP
    # velocity lag
    if kind == "quadratic_spline" and T - 2 * info["ta"] > 0:
        t1, t2 = info["ta"], T - info["ta"]
        sel = (t >= t1 - tol) & (t <= t2 + tol)
        lag = np.max(sg * (yc[sel] - x[sel]))
    else:
        tstar = T / 2
        lag = np.interp(tstar, t, sg * (yc - x))
    over = max(0.0, np.max(sg * (y - D)))
    e = np.abs(y - D)
    inside = e <= BAND
    if not inside[-1]:
        settle = None
    else:
        out_idx = np.nonzero(~inside)[0]
        if len(out_idx) == 0:
            settle = 0.0
        else:
            j = out_idx[-1]
            settle = interp_cross(t[j], t[j + 1], e[j], e[j + 1], BAND)
    in_idx = np.nonzero(inside)[0]
    if len(in_idx) == 0:
        reach = None
    elif in_idx[0] == 0:
        reach = 0.0
    else:
        j = in_idx[0]
        reach = interp_cross(t[j - 1], t[j], e[j - 1], e[j], BAND)
    tn = t[-1]
    w0 = max(tn - 1.0, T) if T < tn else max(tn - 1.0, 0.0)
    win = t >= w0 - tol
    resid = 0.5 * (np.max(y[win]) - np.min(y[win]))
    peak = sg * np.max(sg * ycor)
    track = np.max(np.abs(y - yc))
    return dict(velocity_lag_deg=lag / DEG, overshoot_deg=over / DEG, settling_time_s=settle,
                reach_time_s=reach, residual_vibration_deg=resid / DEG,
                residual_window_start_s=w0, peak_command_deg=peak / DEG,
                max_tracking_error_deg=track / DEG)


def main():
    header = (f"# flexarm feedforward reference; numpy {np.__version__}, scipy {scipy.__version__}, "
              f"python {sys.version.split()[0]}; solve_ivp DOP853 rtol={RTOL} atol={ATOL}; "
              f"paper Table apparatus; 5 s at 1 ms, every 10th sample (10 ms) written; angles in deg\n")
    rows = []
    allm = {"_generated_by": header.strip("# \n"), "settling_band_deg": BAND / DEG, "cases": {}}
    for name, profile, corr, design in CASES:
        t, r, info = simulate(profile, corr, design)
        allm["cases"][name] = metrics(t, r, info)
        for j in range(0, len(t), 10):
            rows.append(f"{name},{t[j]:.6f},{r['cmd'][j] / DEG:.15e},{r['cor'][j] / DEG:.15e},"
                        f"{r['servo'][j] / DEG:.15e},{r['arm'][j] / DEG:.15e}")
        print(name, allm["cases"][name])
    with open("tests/data/feedforward/reference.csv", "w") as f:
        f.write(header)
        f.write("case,t_s,command_deg,corrected_command_deg,servo_deg,arm_deg\n")
        f.write("\n".join(rows) + "\n")
    fine_rows = []
    for name, profile in [("fig08_quintic_full", ("quintic", 45.0, 1.75, None)),
                          ("septic_full", ("septic", 45.0, 1.75, None))]:
        for label, step, windows in [("fine", 1e-4, [(0.0, 0.03), (1.74, 1.78)]),
                                     ("coarse", 1e-2, [(0.0, 2.5)])]:
            t, v = fine_correction(profile, {}, windows, step)
            fine_rows += [f"{name},{label},{tt:.6f},{vv / DEG:.15e}" for tt, vv in zip(t, v)]
    with open("tests/data/feedforward/full_correction.csv", "w") as f:
        f.write(header.replace("5 s at 1 ms, every 10th sample (10 ms) written", "full correction only, "
                               "right-hand limits; fine: 0.1 ms near the jumps, coarse: 10 ms"))
        f.write("case,grid,t_s,corrected_command_deg\n")
        f.write("\n".join(fine_rows) + "\n")
    with open("tests/data/feedforward/metrics.json", "w") as f:
        json.dump(allm, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
