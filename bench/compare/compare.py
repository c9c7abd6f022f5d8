"""Time python-control and scipy on the same work as flexarm's bench_tasks, and print ratios.

Tasks (the paper's apparatus, Table values):
  sim_paper      servo-and-arm (4 states), 1 ms over 5 s (5001 samples), the quadratic spline with the
                 simple correction, end to end (discretisation + corrected command + simulation)
  freq_1e4       frequency response of the uncompensated open loop L(s) at 10^4 frequencies
  freq_1e5       the same at 10^5
  margins        stability margins of L(s) (uncompensated, G = 0.1 so that it is stable)
  ref loop       a hand-written C exact-discretisation loop (scalar, and 8 lanes side by side)
"""
import argparse, json, platform, subprocess, sys, time
import numpy as np, scipy, scipy.signal as sig, control

TAU, G, M, K, ZA = 0.005, 3.40, 0.60, 33.0, 0.01
WA = (K / M) ** 0.5
DEG = np.pi / 180


def best_of(f, n):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter(); f(); best = min(best, time.perf_counter() - t0)
    return best


def spline(t):
    a, ta, tc, d = 120 * DEG, 0.25, 1.75, 45 * DEG
    t = np.asarray(t)
    pos = np.where(t < ta, 0.5 * a * t**2, np.where(t < tc - ta, 0.5 * a * ta**2 + a * ta * (t - ta), d - 0.5 * a * (tc - t) ** 2))
    acc = np.where(t < ta, a, np.where(t < tc - ta, 0.0, -a))
    pos = np.where(t >= tc, d, pos); acc = np.where(t >= tc, 0.0, acc)
    return pos, acc


def servo_arm_ss():
    A = np.array([[0, 1, 0, 0], [-G / TAU, -1 / TAU, 0, 0], [0, 0, 0, 1], [WA**2, 2 * ZA * WA, -WA**2, -2 * ZA * WA]])
    B = np.array([[0], [G / TAU], [0], [0]])
    C = np.array([[0, 0, 1, 0]]); D = np.zeros((1, 1))
    return A, B, C, D


def open_loop():
    s = control.tf("s")
    return (G / (1 + TAU * s)) * (1 / s) * (WA**2 / (s**2 + 2 * ZA * WA * s + WA**2)) * (1 + 2 * ZA / WA * s)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--flexarm", required=True)
    ap.add_argument("--ref-loop", required=True, help="C loop built with -O3 (baseline x86-64, as cargo builds)")
    ap.add_argument("--ref-loop-native", required=True, help="C loop built with -O3 -march=native")
    args = ap.parse_args()
    fx = json.load(open(args.flexarm))
    A, B, C, D = servo_arm_ss()
    T = np.linspace(0, 5, 5001)

    def pc_sim():
        pos, acc = spline(T)
        u = pos + acc / WA**2
        sys_ = control.ss(A, B, C, D)
        control.forced_response(sys_, T, u)

    def scipy_lsim():
        pos, acc = spline(T)
        u = pos + acc / WA**2
        sig.lsim((A, B, C, D), u, T)

    L = open_loop()
    w4 = np.logspace(-1, 3, 10_000); w5 = np.logspace(-1, 3, 100_000)
    num, den = L.num[0][0], L.den[0][0]
    L01 = open_loop() * (0.1 / G)
    rows = []
    t = best_of(pc_sim, 30); rows.append(("sim_paper", "python-control forced_response", t))
    t = best_of(scipy_lsim, 30); rows.append(("sim_paper", "scipy lsim", t))
    t = best_of(lambda: control.frequency_response(L, w4), 30); rows.append(("freq_1e4", "python-control frequency_response", t))
    t = best_of(lambda: sig.freqs(num, den, worN=w4), 30); rows.append(("freq_1e4", "scipy freqs", t))
    t = best_of(lambda: control.frequency_response(L, w5), 10); rows.append(("freq_1e5", "python-control frequency_response", t))
    t = best_of(lambda: control.stability_margins(L01), 30); rows.append(("margins", "python-control stability_margins", t))
    mats = " ".join(map(str, ref_matrices()))
    ref = json.loads(subprocess.run([args.ref_loop], input=mats, capture_output=True, text=True, check=True).stdout)
    refn = json.loads(subprocess.run([args.ref_loop_native], input=mats, capture_output=True, text=True, check=True).stdout)

    print(f"machine: {platform.processor() or platform.machine()}, {cpu_name()}; python {sys.version.split()[0]}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}, control {control.__version__}")
    # flexarm's variants of each task: sim_paper = simulate + metrics with fresh output vectors;
    # simulate_only = without metrics; simulate_into_reused = output buffers reused (a loop).
    variants = {
        "sim_paper": ["sim_paper", "sim_paper_simulate_only", "sim_paper_simulate_into_reused"],
        "margins": ["margins", "margins_and_least_phase"],
    }
    print(f"{'task':<12} {'other tool':<36} {'other':>12} {'flexarm task':<32} {'flexarm':>12} {'ratio':>9}")
    for task, tool, t in rows:
        for key in variants.get(task, [task]):
            f = fx.get(key)
            ratio = f"{t / f:9.1f}x" if f else "      n/a"
            print(f"{task:<12} {tool:<36} {t * 1e6:10.1f}us {key:<32} {f * 1e6 if f else float('nan'):10.2f}us {ratio}")
    for name, r in (("-O3", ref), ("-O3 -march=native", refn)):
        print(f"hand-written C loop ({name}): {r['scalar_ns_per_step']:.2f} ns/step scalar; 8 lanes: "
              f"{r['lanes8_ns_per_step_per_sim']:.2f} ns/step/sim shared matrices, "
              f"{r['lanes8_own_matrices_ns_per_step_per_sim']:.2f} with each lane's own matrices")
    if "step_ns" in fx:
        print(f"flexarm scalar step: {fx['step_ns']:.2f} ns/step = {fx['step_ns'] / ref['scalar_ns_per_step']:.2f}x the C loop (-O3)")
    if "batch_step_ns_per_sim" in fx:
        print(f"flexarm batched (8 lanes, own matrices): {fx['batch_step_ns_per_sim']:.2f} ns/step/sim = "
              f"{fx['batch_step_ns_per_sim'] / ref['lanes8_own_matrices_ns_per_step_per_sim']:.2f}x the C loop (-O3)")
    for task, per in (("sweep_1e4", "combination"),):
        if task in fx:
            print(f"flexarm sweep of 10^4 paper scenarios with metrics: {fx[task]:.3f} s; python-control one at a time "
                  f"(forced_response only): {rows[0][2] * 1e4:.1f} s")

def ref_matrices():
    A, B, _, _ = servo_arm_ss()
    h = 0.001
    n, m = 4, 1
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n] = A * h; big[:n, n:n + m] = B * h; big[n:n + m, n + m:] = np.eye(m)
    from scipy.linalg import expm
    e = expm(big)
    phi, g0, g1 = e[:n, :n], e[:n, n:n + m], e[:n, n + m:]
    return list(phi.ravel()) + list((g0 - g1).ravel()) + list(g1.ravel())


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


if __name__ == "__main__":
    main()
