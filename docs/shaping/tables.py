#!/usr/bin/env python3
"""The tables of docs/shaping.md from the sweeps' CSVs (docs/shaping/<sweep>/sweep.csv).

    python3 docs/shaping/tables.py        # prints the Markdown tables, the winners and the
                                          # damping-error tables

Standard library only. Each machine/profile has two sweeps: `-shapers` (shaper.type) and
`-corrections` (feedforward.correction); the rows are merged, methods keyed by their value.
"""
import csv
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
MACHINES = [("paper", "the paper's apparatus"), ("fast", "a stiff fast servo"), ("heavy", "a heavy payload")]
PROFILES = ["quintic", "spline"]
ORDER = ["none", "simple", "full", "zv", "zvd", "ei", "mzv"]
LABEL = {"none": "none", "simple": "simple", "full": "full", "zv": "ZV", "zvd": "ZVD", "ei": "EI", "mzv": "MZV"}
# Indices of the 13 masses 0.5 m … 2 m: −50 %, −25 %, 0, +25 %, +50 %, +100 %.
COLUMNS = [(0, "−50 %"), (2, "−25 %"), (4, "0"), (6, "+25 %"), (8, "+50 %"), (12, "+100 %")]


def load(machine, profile):
    methods = {}
    for fam, key in (("shapers", "shaper.type"), ("corrections", "feedforward.correction")):
        path = os.path.join(HERE, f"shaping-{machine}-{profile}-{fam}", "sweep.csv")
        with open(path) as f:
            for row in csv.DictReader(f):
                methods.setdefault(row[key], []).append(row)
    for rows in methods.values():
        rows.sort(key=lambda r: float(r["arm.mass_kg"]))
    return methods


def num(cell):
    return math.inf if cell == "" else float(cell)


def fmt_t(x, run_s):
    return f"> {run_s:g} s" if math.isinf(x) else f"{x:.2f} s"


def best(names, stats, i):
    """The winners of column i: every method within 1 % (residuals: or 0.001 deg) of the best;
    ties are listed, and a column where nothing is finite says so."""
    lo = min(stats[n][i] for n in names)
    if math.isinf(lo):
        return "none settles"
    slack = max(0.01 * lo, 0.001 if i < 2 else 0.0)
    return ", ".join(LABEL[n] for n in names if stats[n][i] <= lo + slack)


def main():
    winners = []
    for machine, title in MACHINES:
        for profile in PROFILES:
            m = load(machine, profile)
            names = [n for n in ORDER if n in m]
            run_s = {"paper": 6, "fast": 3, "heavy": 12}[machine]
            print(f"#### {title.capitalize()}, {profile}\n")
            print("| method | " + " | ".join(f"residual {c} [deg]" for _, c in COLUMNS)
                  + " | worst residual | settling at 0 | worst settling | peak command | peak servo speed |")
            print("|---" * (len(COLUMNS) + 6) + "|")
            stats = {}
            for n in names:
                rows = m[n]
                res = [float(r["residual_vibration_deg"]) for r in rows]
                st = [num(r["settling_time_s"]) for r in rows]
                peak = max(float(r["peak_command_deg"]) for r in rows)
                speed = max(float(r["peak_servo_velocity_deg_s"]) for r in rows)
                stats[n] = (max(res), res[4], max(st), st[4])
                cells = [f"{res[i]:.3f}" for i, _ in COLUMNS]
                print(f"| {LABEL[n]} | " + " | ".join(cells)
                      + f" | {max(res):.3f} | {fmt_t(st[4], run_s)} | {fmt_t(max(st), run_s)} | {peak:.2f} deg"
                      + f" | {speed:.1f} deg/s |")
            print()
            winners.append((f"{title}, {profile}",) + tuple(best(names, stats, i) for i in range(4)))
    print("#### Winners\n")
    print("| machine, profile | lowest worst-case residual | lowest residual at 0 | lowest worst-case settling | fastest settling at 0 |")
    print("|---|---|---|---|---|")
    for w in winners:
        print("| " + " | ".join(w) + " |")
    damping()


DAMPING = ["0", "0.005", "0.01", "0.02", "0.05", "0.1"]


def damping():
    """The damping-error tables: the paper's apparatus, arm.damping_ratio 0 … 0.1."""
    for profile in PROFILES:
        methods = {}
        for fam, key in (("corrections", "feedforward.correction"), ("shapers", "shaper.type")):
            path = os.path.join(HERE, f"shaping-paper-{profile}-damping-{fam}", "sweep.csv")
            with open(path) as f:
                for row in csv.DictReader(f):
                    methods.setdefault(row[key], {})[row["arm.damping_ratio"]] = row
        print(f"\n**{profile.capitalize()}**\n")
        print("| method | ζ = 0 | 0.005 | 0.01 (design) | 0.02 | 0.05 | 0.1 | worst over 0…0.1 [deg]"
              " | settling at ζ = 0 / 0.01 / 0.1 | peak servo speed |")
        print("|---" * 10 + "|")
        for n in [n for n in ORDER if n in methods]:
            d = methods[n]
            worst = max(float(r["residual_vibration_deg"]) for r in d.values())
            speed = max(float(r["peak_servo_velocity_deg_s"]) for r in d.values())
            st = " / ".join(fmt_t(num(d[z]["settling_time_s"]), 6) for z in ("0", "0.01", "0.1"))
            cells = " | ".join(f"{float(d[z]['residual_vibration_deg']):.3f}" for z in DAMPING)
            print(f"| {LABEL[n]} | {cells} | {worst:.3f} | {st} | {speed:.1f} deg/s |")


if __name__ == "__main__":
    main()
