"""A large sweep on a Dask cluster: each task runs one deterministic shard of the sweep.

    python python/examples/dask_sweep.py                         # a LocalCluster on this machine
    python python/examples/dask_sweep.py --steps 40 --shards 8   # 40 x 40 x 3 = 4800 runs
    python python/examples/dask_sweep.py --scheduler tcp://host:8786   # the same on a real cluster

The sweep: the quintic move of Fig. 8 over the payload mass and the servo gain, for each
feedforward correction (the design model keeps the paper's Table, so the corrections meet model
error). Shard k of n is combinations k, k+n, k+2n, ... (`flexarm.sweep(..., shard=(k, n))`);
inside a task the shard runs on all the worker's cores with the GIL released, so give each
worker one thread (`threads_per_worker=1`) and as many processes as machines x cores allow.
The shards' rows are put together by their `combination` index: exactly the whole sweep's rows.
"""
import argparse
import pathlib
import time

import numpy as np

import flexarm

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"


def vary(steps):
    return {
        "arm.mass_kg": {"from": 0.3, "to": 1.2, "steps": steps},
        "servo.gain_per_s": {"from": 2.0, "to": 6.0, "steps": steps},
        "feedforward.correction": ["none", "simple", "full"],
    }


def run_shard(base_toml, steps, k, n):
    """One task: shard k of n (the scenario travels as its TOML text)."""
    base = flexarm.Scenario.from_toml(base_toml, "fig08-quintic-full.toml")
    return flexarm.sweep(base, vary(steps), shard=(k, n))


def merge(parts):
    """The shards' columns as one table in combination order."""
    order = np.argsort(np.concatenate([p["combination"] for p in parts]), kind="stable")
    return {c: np.concatenate([p[c] for p in parts])[order] for c in parts[0]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20, help="values per numeric key")
    ap.add_argument("--shards", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster processes")
    ap.add_argument("--scheduler", help="address of a running scheduler (else a LocalCluster)")
    ap.add_argument("--check", action="store_true", help="compare with a local whole sweep")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    base_toml = (EXAMPLES / "fig08-quintic-full.toml").read_text()
    total = flexarm.sweep_len(vary(args.steps))
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        start = time.perf_counter()
        futures = [client.submit(run_shard, base_toml, args.steps, k, args.shards, pure=False)
                   for k in range(args.shards)]
        table = merge(client.gather(futures))
        elapsed = time.perf_counter() - start
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

    assert table["combination"].tolist() == list(range(total))
    print(f"{total} combinations in {args.shards} shards: {elapsed:.2f} s")
    for corr in ("none", "simple", "full"):
        sel = table["feedforward.correction"] == corr
        print(f"  {corr:>6}: worst residual vibration "
              f"{np.nanmax(table['residual_vibration_deg'][sel]):.3f} deg")
    if args.check:
        whole = flexarm.sweep(flexarm.Scenario.from_toml(base_toml, "fig08-quintic-full.toml"),
                              vary(args.steps))
        for c in whole:
            a, b = table[c], whole[c]
            same = np.array_equal(a, b, equal_nan=True) if a.dtype.kind == "f" else a.tolist() == b.tolist()
            assert same, c
        print("  the shards' rows are the whole sweep's rows")
    return table


if __name__ == "__main__":
    main()
