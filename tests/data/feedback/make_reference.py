#!/usr/bin/env python3
"""Independent reference data for flexarm's arm-tip feedback analysis and simulation (issue 4).

Run by hand from the repository root:  /work/pyenv/bin/python tests/data/feedback/make_reference.py
Writes tests/data/feedback/loops.json (frequency responses, margins, closed-loop poles) and
tests/data/feedback/time_response.csv (closed-loop ramp responses of Figs. 11 and 13).

Independence from the Rust code:
* Each loop is written here as numerator/denominator polynomials, built from the paper's
  formulas (Eq. 17's factors and the compensators of Eqs. 18-20) with numpy polynomial
  products; python-control 0.10 computes the frequency response (sys(1j w)), the margins
  (stability_margins(returnall=True), its 'poly' method) and the closed-loop poles
  (feedback(L, 1).poles(), numpy roots of the companion matrix).
* The time responses come from the closed-loop transfer functions Y/Y_c and X/Y_c (polynomial
  algebra here: G C P / (1 + G C H P)), simulated by scipy.signal.lsim with linear
  interpolation of the input (exact for the ramp, which is linear between the samples) -- not
  by the Rust realisation from the plant's states.

python-control's margins are unreliable on loops with zeros of L on the imaginary axis (the
P-D^2 term 1 + a2 s^2): its real-axis-crossing polynomial has a root where L(jw) = 0 (w = 5 for
a2 = 0.04), which it keeps or drops depending on the sign of the rounding error in Re L(j5)
(w180_resp <= 0; here L(j5) = +4.6e-16 - 2.1e-16j, so it is dropped, by luck); and its summary
control.margin() reports the crossover with the least |PM|, -43.5 deg, for the pd_forward loop,
which is stable. The file records what it returns; the Rust tests say so and check the verdict
of those loops against the closed-loop poles instead.
"""
import json
import sys

import control
import numpy as np
import scipy
from numpy.polynomial import Polynomial as P
from scipy import signal

TAU = 0.005
G = 3.40
M = 0.60
K = 33.0
ZETA = 0.01
WA = np.sqrt(K / M)


def poly(*asc):
    return P(list(asc))


def eq17(g=G, tau=TAU, wa=WA, zeta=ZETA):
    """(a)(b)(c)(d) of Eq. 17 as (num, den) numpy Polynomials (ascending)."""
    num = P([g]) * P([wa * wa]) * P([1.0, 2.0 * zeta / wa])
    den = P([1.0, tau]) * P([0.0, 1.0]) * P([wa * wa, 2.0 * zeta * wa, 1.0])
    return num, den


def paper_loop(scheme, g=G):
    num, den = eq17(g)
    if scheme == "double_lead":
        num = num * P([1.0, 0.2]) ** 2
    elif scheme == "pd_forward":
        num = num * P([1.0, 0.2]) * P([1.0, 0.0, 0.04])
    elif scheme == "pd_forward_a2_0.01":
        num = num * P([1.0, 0.1]) * P([1.0, 0.0, 0.01])
    elif scheme == "custom_lead_lag":
        num = num * P([1.0, 0.3]) * P([1.0, 0.2])
        den = den * P([1.0, 0.03]) * P([1.0, 0.01])
    return num, den


LOOPS = [
    # (name, num asc, den asc, design gain, has imaginary-axis zeros)
    ("paper_none", *paper_loop("none"), G, False),
    ("paper_double_lead", *paper_loop("double_lead"), G, False),
    ("paper_pd_forward", *paper_loop("pd_forward"), G, True),
    ("paper_none_g0.1", *paper_loop("none", 0.1), 0.1, False),
    ("paper_double_lead_g10", *paper_loop("double_lead", 10.0), 10.0, False),
    ("pd_forward_a2_0.01", *paper_loop("pd_forward_a2_0.01"), G, True),
    ("custom_lead_lag", *paper_loop("custom_lead_lag"), G, False),
    ("third_order_routh", poly(1.0), poly(0.0, 2.0, 3.0, 1.0), 1.0, False),
    ("third_order_routh_k10", poly(10.0), poly(0.0, 2.0, 3.0, 1.0), 10.0, False),
    ("rhp_pole_stabilised", poly(20.0, 10.0), poly(-1.0, 0.0, 1.0) * P([5.0, 1.0]), 10.0, False),
    ("rhp_pole_unstable", poly(1.0), P([-1.0, 1.0]) * P([3.0, 1.0]), 1.0, False),
    ("conditionally_stable", P([2.0]) * P([1.0, 1.0]) ** 2, poly(0.0, 0.0, 0.0, 1.0), 2.0, False),
    ("nonminimum_phase", poly(1.0, -1.0), poly(0.0, 2.0, 1.0), 1.0, False),
    ("resonant_multi_crossover", P([25.0, 0.1, 1.0]) * P([8.0]),
     P([0.0, 1.0]) * P([1.0, 0.02, 1.0]) * P([10.0, 1.0]), 8.0, False),
]


def to_tf(num, den):
    # python-control wants descending coefficients
    return control.tf(num.coef[::-1].tolist(), den.coef[::-1].tolist())


def num_or_null(x):
    """JSON has no inf/nan: non-finite numbers become null."""
    x = float(x)
    return x if np.isfinite(x) else None


def cplx(z):
    return [float(np.real(z)), float(np.imag(z))]


def main():
    out = {
        "generator": "tests/data/feedback/make_reference.py",
        "tools": {
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "control": control.__version__,
        },
        "conventions": "coefficients ascending in s; omega rad/s; phase margin deg "
                       "((angle mod 360) - 180); gain margin 1/|L| at phase crossovers",
        "loops": [],
    }
    for name, num, den, gain, axis_zeros in LOOPS:
        sys_ = to_tf(num, den)
        w = np.unique(np.concatenate([np.logspace(-2, 4, 61), [WA, 5.0, 8.0, 12.0]]))
        resp = sys_(1j * w)
        gm, pm, sm, wpc, wgc, wms = control.stability_margins(sys_, returnall=True)
        with np.errstate(all="ignore"):
            summary = control.margin(sys_)  # (gm, pm, wpc, wgc): the "worst" margins
        cl = control.feedback(sys_, 1)
        poles = np.sort_complex(cl.poles())
        out["loops"].append({
            "name": name,
            "num": num.coef.tolist(),
            "den": den.coef.tolist(),
            "gain_per_s": gain,
            "imaginary_axis_zeros": axis_zeros,
            "omega_rad_s": w.tolist(),
            "response": [cplx(z) for z in resp],
            "gain_margins": [float(x) for x in np.atleast_1d(gm)],
            "phase_crossovers_rad_s": [float(x) for x in np.atleast_1d(wpc)],
            "phase_margins_deg": [float(x) for x in np.atleast_1d(pm)],
            "gain_crossovers_rad_s": [float(x) for x in np.atleast_1d(wgc)],
            "stability_margin": [float(x) for x in np.atleast_1d(sm)],
            "margin_summary_gm_pm_wpc_wgc": [num_or_null(x) for x in summary],
            "closed_loop_poles": [cplx(p) for p in poles],
            "stable": bool(np.all(np.real(poles) < 0)),
        })
    with open("tests/data/feedback/loops.json", "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")

    # Closed-loop ramp responses (45 deg in 1.5 s), 10 ms samples over 5 s.
    h = 0.01
    t = np.arange(0, 501) * h
    yc = np.where(t < 1.5, 45.0 * t / 1.5, 45.0)
    rows = {"t_s": t, "command_deg": yc}
    for scheme in ["double_lead", "pd_forward"]:
        num, den = paper_loop(scheme)  # L = N/D, char = D + N
        chi = den + num
        c = P([1.0, 0.2]) if scheme == "pd_forward" else P([1.0])
        # P = Y/U = wa^2 (1 + 2 zeta s/wa) / (s (1 + tau s)(s^2 + 2 zeta wa s + wa^2));
        # Px = X/U = 1/(s(1 + tau s)). With D = D_P (H, C polynomial):
        # Y/Yc = G C N_P / chi, X/Yc = G C N_Px / chi, N_Px = s^2 + 2 zeta wa s + wa^2.
        ny = P([G]) * c * P([WA * WA]) * P([1.0, 2.0 * ZETA / WA])
        nx = P([G]) * c * P([WA * WA, 2.0 * ZETA * WA, 1.0])
        for label, nn in [("servo", nx), ("arm", ny)]:
            sysd = signal.lti(nn.coef[::-1], chi.coef[::-1])
            _, y, _ = signal.lsim(sysd, yc, t, interp=True)
            rows[f"{scheme}_{label}_deg"] = y
    header = (
        "# Closed-loop ramp responses (45 deg in 1.5 s) of Figs. 11 and 13 by scipy.signal.lsim "
        "(linear input interpolation) of Y/Y_c and X/Y_c built by polynomial algebra. "
        f"python {sys.version.split()[0]}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"control {control.__version__}. Generated by tests/data/feedback/make_reference.py\n"
    )
    keys = list(rows.keys())
    with open("tests/data/feedback/time_response.csv", "w") as f:
        f.write(header)
        f.write(",".join(keys) + "\n")
        for i in range(len(t)):
            f.write(",".join(repr(float(rows[k][i])) for k in keys) + "\n")


if __name__ == "__main__":
    main()
