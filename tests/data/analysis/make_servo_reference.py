#!/usr/bin/env python3
"""Reference values for flexarm's servo-position analysis (issue 13: `flexarm analyze` on a
scenario without [feedback]), from python-control and scipy, built from the physical parameters
(not read from flexarm).

The paper's apparatus: tau_d = 0.005 s, G = 3.4 1/s, m = 0.6 kg, k = 33 N/m, zeta_a = 0.01,
w_a = sqrt(k/m), p = w_a/(2 zeta_a).
- Position loop L = G/(s (1 + tau_d s)): control.stability_margins (returnall), delay margins
  PM/wgc, Ms = max|1/(1+L)|, Mt = max|L/(1+L)| (dense log grid 1e-3..1e4 rad/s, 400 000 points,
  refined by scipy.optimize.minimize_scalar), control.bandwidth(feedback(L, 1)).
- Command to tip Y/Y_c = P C Sh with P = G/(tau_d s^2 + s + G) * (w_a^2 + 2 zeta_a w_a s)/(s^2 +
  2 zeta_a w_a s + w_a^2) (Eq. 11) and the corrections C: none 1; simple 1 + s^2/w_a^2 (Eq. 13);
  full (1 + s/G + tau_d s^2/G)(1 + s/p + s^2/w_a^2)/(1 + s/p) (Eqs. 15-16). Per correction:
  |P C| at w_a (control.TransferFunction evaluated at j w_a) and its peak on the same grid.
  Shaped: the ZV shaper designed at (w_a, zeta_a): amplitudes 1/(1+K), K/(1+K), K =
  exp(-zeta pi/sqrt(1 - zeta^2)), times 0 and pi/(w_a sqrt(1 - zeta^2)); Sh(jw) = sum A_i e^{-j w t_i};
  |P C Sh| at w_a and its peak on a dense grid over 1e-3..1e4 rad/s (400 000 log points plus a
  uniform grid of step pi/(64 t_2)) refined by minimize_scalar.
Run:  python3 make_servo_reference.py  (writes servo_reference.json beside it).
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
P_LEAD = WA / (2 * ZETA)


def tf_asc(num, den):
    return control.tf(list(reversed(num)), list(reversed(den)))


def fl(x):
    x = float(x)
    return x if math.isfinite(x) else None


def refine_max(f, w_grid):
    m = np.abs(f(w_grid))
    i = int(np.argmax(m))
    lo, hi = w_grid[max(i - 1, 0)], w_grid[min(i + 1, len(w_grid) - 1)]
    if hi <= lo:
        return float(m[i]), float(w_grid[i])
    r = scipy.optimize.minimize_scalar(
        lambda w: -abs(f(np.array([w]))[0]), bounds=(lo, hi), method="bounded",
        options={"xatol": 1e-13 * hi},
    )
    if -r.fun > m[i]:
        return float(-r.fun), float(r.x)
    return float(m[i]), float(w_grid[i])


LOG_GRID = np.logspace(-3, 4, 400_000)
L = tf_asc([G], [0.0, 1.0, TAU_D])
n, d = np.poly1d(L.num[0][0]), np.poly1d(L.den[0][0])
S = lambda w: d(1j * w) / (d(1j * w) + n(1j * w))  # noqa: E731
T = lambda w: n(1j * w) / (d(1j * w) + n(1j * w))  # noqa: E731
gms, pms, sms, wpcs, wgcs, wmss = control.stability_margins(L, returnall=True)
ms, wms = refine_max(S, LOG_GRID)
mt, wmt = refine_max(T, LOG_GRID)
out = {
    "tools": {"python": sys.version.split()[0], "control": control.__version__,
              "scipy": scipy.__version__, "numpy": np.__version__},
    "position_loop": {
        "open_loop": {"num": [G], "den": [0.0, 1.0, TAU_D]},
        "gain_crossovers_rad_s": [fl(x) for x in np.atleast_1d(wgcs)],
        "phase_margins_deg": [fl(x) for x in np.atleast_1d(pms)],
        "phase_crossovers_rad_s": [fl(x) for x in np.atleast_1d(wpcs)],
        "delay_margins_s": [fl((p % 360) * math.pi / 180 / w) for p, w in
                            zip(np.atleast_1d(pms), np.atleast_1d(wgcs))],
        "sensitivity_peak": ms, "sensitivity_peak_rad_s": wms,
        "complementary_sensitivity_peak": mt, "complementary_sensitivity_peak_rad_s": wmt,
        "bandwidth_rad_s": fl(control.bandwidth(control.feedback(L, 1))),
        "closed_loop_poles": sorted([[float(p.real), float(p.imag)] for p in control.feedback(L, 1).poles()]),
    },
    "command_to_tip": {},
}
P = tf_asc([G], [G, 1.0, TAU_D]) * tf_asc([WA**2, 2 * ZETA * WA], [WA**2, 2 * ZETA * WA, 1.0])
C = {
    "none": tf_asc([1.0], [1.0]),
    "simple": tf_asc([1.0, 0.0, 1.0 / WA**2], [1.0]),
    "full": tf_asc([1.0, 1.0 / G, TAU_D / G], [1.0]) * tf_asc([1.0, 1.0 / P_LEAD, 1.0 / WA**2], [1.0, 1.0 / P_LEAD]),
}
KZ = math.exp(-ZETA * math.pi / math.sqrt(1 - ZETA**2))
ZV = {"times_s": [0.0, math.pi / (WA * math.sqrt(1 - ZETA**2))], "amplitudes": [1 / (1 + KZ), KZ / (1 + KZ)]}


def sh(w):
    return sum(a * np.exp(-1j * w * t) for a, t in zip(ZV["amplitudes"], ZV["times_s"]))


t2 = ZV["times_s"][1]
SHAPED_GRID = np.unique(np.concatenate([LOG_GRID, np.arange(1e-3, 1e4, math.pi / (64 * t2))]))
for name, c in C.items():
    pc = P * c
    pn, pd = np.poly1d(pc.num[0][0]), np.poly1d(pc.den[0][0])
    f = lambda w: pn(1j * w) / pd(1j * w)  # noqa: E731
    fs = lambda w: f(w) * sh(w)  # noqa: E731
    pk, wpk = refine_max(f, LOG_GRID)
    spk, swpk = refine_max(fs, SHAPED_GRID)
    out["command_to_tip"][name] = {
        "magnitude_at_omega_a": float(abs(pc(1j * WA))),
        "peak": pk, "peak_rad_s": wpk,
        "zv_magnitude_at_omega_a": float(abs(f(np.array([WA]))[0] * sh(WA))),
        "zv_peak": spk, "zv_peak_rad_s": swpk,
    }
out["zv_shaper"] = ZV
out["omega_a_rad_s"] = WA
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "servo_reference.json")
with open(path, "w") as fh:
    json.dump(out, fh, indent=1)
    fh.write("\n")
print(json.dumps(out, indent=1))
