#!/usr/bin/env python3
"""Reference values for flexarm's loop robustness analysis (issue 13), from python-control and
scipy — an independent tool, computing on a grid and with an optimiser where flexarm takes
polynomial roots.

The loops are built here from the physical parameters, not read from flexarm: the paper's plant
(tau_d = 0.005 s, G = 3.4 1/s, m = 0.6 kg, k = 33 N/m, zeta_a = 0.01) under arm-tip feedback,
L = G C H P with Eq. 17's factors
    (a) G/(1 + tau_d s)   (b) 1/s   (c) w_a^2/(s^2 + 2 zeta_a w_a s + w_a^2)   (d) 1 + 2 (zeta_a/w_a) s,
w_a = sqrt(k/m), times the compensator: none; the double lead (1 + a s)^2, a = 0.2 s; the P-D
forward (1 + a1 s), a1 = 0.2 s, with the P-D^2 feedback (1 + a2 s^2), a2 = 0.04 s^2. Two
generated loops (fixed coefficients, written below) add a stable type-0 loop with a lightly
damped mode and a type-1 loop with two gain crossovers.

Per loop: python-control's stability_margins (gm, pm, wcg, wcp, and all crossovers with
returnall=True); the sensitivity peak Ms = max |1/(1+L)| and Mt = max |L/(1+L)| on a dense
log grid (10^-3..10^4 rad/s, 400 000 points) refined by scipy.optimize.minimize_scalar (bounded,
in log omega, xatol 1e-12) around the grid's best; control.bandwidth of the closed loop
feedback(L, 1). Run:  python3 make_reference.py  (writes reference.json beside it).
"""
import json
import math
import os
import sys

import control
import numpy as np
import scipy
import scipy.optimize

TAU_D, G, M, K, ZETA = 0.005, 3.4, 0.6, 33.0, 0.01
WA = math.sqrt(K / M)


def tf_asc(num, den):
    """A transfer function from ascending coefficients."""
    return control.tf(list(reversed(num)), list(reversed(den)))


def plant():
    a = tf_asc([G], [1.0, TAU_D])
    b = tf_asc([1.0], [0.0, 1.0])
    c = tf_asc([WA**2], [WA**2, 2 * ZETA * WA, 1.0])
    d = tf_asc([1.0, 2 * ZETA / WA], [1.0])
    return a * b * c * d


LOOPS = {
    "uncompensated": plant(),
    "double_lead": plant() * tf_asc([1.0, 0.4, 0.04], [1.0]),  # (1 + 0.2 s)^2
    "pd_forward": plant() * tf_asc([1.0, 0.2], [1.0]) * tf_asc([1.0, 0.0, 0.04], [1.0]),
    # Generated: 1.2 (1 + 0.5 s) / ((1 + s)(1 + 0.05 s)(s^2/400 + 0.02 s + 1)), type 0 (zeta 0.2 at 20 rad/s).
    "generated_type0_resonant": tf_asc([1.2, 0.6], [1.0, 1.05, 0.05])
    * tf_asc([1.0], [1.0, 0.02, 1.0 / 400.0]),
    # Generated: 30 (1 + 0.3 s)^2 / (s (1 + 2 s)(1 + 0.01 s)^2), type 1.
    "generated_type1": tf_asc([30.0, 18.0, 2.7], [0.0, 1.0, 2.02, 0.0401, 0.0002]),
}


def asc(p):
    """Ascending coefficients of a numpy-style (descending) array."""
    return [float(c) for c in reversed(np.atleast_1d(np.squeeze(p)))]


def peak(f):
    """max over omega of |f(j omega)|: dense log grid, then a bounded scalar refinement."""
    w = np.logspace(-3, 4, 400_000)
    m = np.abs(f(w))
    i = int(np.argmax(m))
    lo, hi = math.log(w[max(i - 1, 0)]), math.log(w[min(i + 1, len(w) - 1)])
    r = scipy.optimize.minimize_scalar(
        lambda lw: -abs(f(np.array([math.exp(lw)]))[0]),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-12},
    )
    wm = math.exp(r.x)
    vm = float(-r.fun)
    if m[i] >= vm:
        wm, vm = float(w[i]), float(m[i])
    return vm, wm, bool(i == 0 or i == len(w) - 1)


def fl(x):
    x = float(x)
    return x if math.isfinite(x) else None


out = {
    "tools": {
        "python": sys.version.split()[0],
        "control": control.__version__,
        "scipy": scipy.__version__,
        "numpy": np.__version__,
    },
    "grid": "logspace(-3, 4, 400000) rad/s, refined by scipy.optimize.minimize_scalar (bounded, xatol 1e-12 in ln w)",
    "loops": {},
}
for name, L in LOOPS.items():
    num, den = L.num[0][0], L.den[0][0]
    n = np.poly1d(num)
    d = np.poly1d(den)

    def ev(p, w):
        return p(1j * w)

    S = lambda w: ev(d, w) / (ev(d, w) + ev(n, w))  # noqa: E731
    T = lambda w: ev(n, w) / (ev(d, w) + ev(n, w))  # noqa: E731
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
    gms, pms, sms, wpcs, wgcs, wmss = control.stability_margins(L, returnall=True)
    ms, wms_, ms_at_end = peak(S)
    mt, wmt, mt_at_end = peak(T)
    cl = control.feedback(L, 1)
    try:
        bw = fl(control.bandwidth(cl))
    except Exception as e:  # noqa: BLE001
        bw = None
        print(f"{name}: bandwidth failed: {e}", file=sys.stderr)
    out["loops"][name] = {
        "open_loop": {"num": asc(num), "den": asc(den)},
        "stability_margins": {
            "gm": fl(gm),
            "pm_deg": fl(pm),
            "sm": fl(sm),
            "wpc_rad_s": fl(wpc),
            "wgc_rad_s": fl(wgc),
        },
        "all_margins": {
            "gm": [fl(x) for x in np.atleast_1d(gms)],
            "pm_deg": [fl(x) for x in np.atleast_1d(pms)],
            "wpc_rad_s": [fl(x) for x in np.atleast_1d(wpcs)],
            "wgc_rad_s": [fl(x) for x in np.atleast_1d(wgcs)],
        },
        "delay_margins_s": [
            fl((p % 360.0) * math.pi / 180.0 / w) if w else None
            for p, w in zip(np.atleast_1d(pms), np.atleast_1d(wgcs))
        ],
        "sensitivity_peak": ms,
        "sensitivity_peak_rad_s": wms_,
        "sensitivity_peak_at_grid_end": ms_at_end,
        "complementary_sensitivity_peak": mt,
        "complementary_sensitivity_peak_rad_s": wmt,
        "complementary_sensitivity_peak_at_grid_end": mt_at_end,
        "bandwidth_rad_s": bw,
        "closed_loop_poles": [[float(p.real), float(p.imag)] for p in cl.poles()],
    }

# What python-control gets wrong: the P-D^2 loop's zeros at +-5j make L(j5) = 0, a root of its
# real-axis-crossing polynomial Im L(jw) = 0 that it keeps or drops on the sign of the rounding
# error in Re L(j5). With a2 one rounding away from 0.04 it reports a phase crossover at 5 rad/s
# with a gain margin of ~1e15 (L passes through the origin there, not through -1). Recorded as
# returned; flexarm excludes axis zeros by construction.
A2_NUDGED = 0.04 * (1 - 1e-16)
L = plant() * tf_asc([1.0, 0.2], [1.0]) * tf_asc([1.0, 0.0, A2_NUDGED], [1.0])
gms, pms, sms, wpcs, wgcs, wmss = control.stability_margins(L, returnall=True)
out["pd_forward_a2_nudged"] = {
    "a2_s2": A2_NUDGED,
    "a2_s2_repr": repr(A2_NUDGED),
    "gm": [fl(x) for x in np.atleast_1d(gms)],
    "wpc_rad_s": [fl(x) for x in np.atleast_1d(wpcs)],
    "wgc_rad_s": [fl(x) for x in np.atleast_1d(wgcs)],
}
# Its summary margins for the (stable) pd_forward loop: the crossover with the least |PM|,
# -43.5 deg at 5.93 rad/s; pm/wgc from it (0.93 s, or a negative delay if taken literally) is not
# the delay margin, which is at the 377 rad/s crossover (7.5 ms).

path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reference.json")
with open(path, "w") as f:
    json.dump(out, f, indent=1)
    f.write("\n")
print(json.dumps(out, indent=1))
