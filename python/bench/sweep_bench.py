"""A 10^4-run sweep from Python against the same sweep by the `flexarm` CLI (issue 14: within
1.5x). Not a timed test: run it by hand and put the figures in docs/performance.md.

    python python/bench/sweep_bench.py [--steps 100] [--repeat 3] [--cli target/release/flexarm]

The sweep: Fig. 8's quintic with the full correction (5 s at 1 ms, 5001 samples a run) over
`steps` payload masses x `steps` servo gains (default 100 x 100 = 10^4 runs; no
`design_model.*` keys, so each correction is designed for its own plant: the work per run is
the same either way). Both sides run the library's sweep on all cores (rayon); the CLI also
validates every combination first and writes sweep.csv, Python returns numpy columns. Best of
`repeat` wall-clock times each.
"""
import argparse
import os
import pathlib
import platform
import subprocess
import tempfile
import time

import numpy as np

import flexarm

REPO = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cli", default=str(REPO / "target" / "release" / "flexarm"))
    args = ap.parse_args()

    vary = {
        "arm.mass_kg": {"from": 0.3, "to": 1.2, "steps": args.steps},
        "servo.gain_per_s": {"from": 2.0, "to": 6.0, "steps": args.steps},
    }
    base_path = REPO / "examples" / "fig08-quintic-full.toml"
    base = flexarm.Scenario.from_file(base_path)
    n = flexarm.sweep_len(vary)

    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        (tmp / "base.toml").write_text(base_path.read_text())
        (tmp / "s.toml").write_text(
            'base = "base.toml"\n[vary]\n'
            f'"arm.mass_kg" = {{ from = 0.3, to = 1.2, steps = {args.steps} }}\n'
            f'"servo.gain_per_s" = {{ from = 2.0, to = 6.0, steps = {args.steps} }}\n'
        )
        cli_times, py_times = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            subprocess.run([args.cli, "sweep", str(tmp / "s.toml"), "--out", str(tmp / "out")],
                           check=True, capture_output=True)
            cli_times.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            cols = flexarm.sweep(base, vary)
            py_times.append(time.perf_counter() - t0)
        # The same numbers as the CLI's CSV (a spot check of the last column).
        with open(tmp / "out" / "sweep.csv") as f:
            f.readline()
            lag = np.array([float(line.split(",")[2] or "nan") for line in f])
        assert np.array_equal(lag, cols["velocity_lag_deg"], equal_nan=True)

    cli_s, py_s = min(cli_times), min(py_times)
    print(f"machine: {platform.machine()}, {os.cpu_count()} logical cores, "
          f"{platform.python_implementation()} {platform.python_version()}, "
          f"numpy {np.__version__}, flexarm {flexarm.__version__}")
    print(f"{n} runs: CLI {cli_s:.2f} s ({n / cli_s:.0f} runs/s), "
          f"Python {py_s:.2f} s ({n / py_s:.0f} runs/s); Python/CLI = {py_s / cli_s:.2f}")
    print(f"  all CLI times {[round(t, 2) for t in cli_times]}, "
          f"Python {[round(t, 2) for t in py_times]}")


if __name__ == "__main__":
    main()
