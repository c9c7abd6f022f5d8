# mypy: disable-error-code="no-untyped-call"
# (dask.distributed's Client and LocalCluster are untyped; flexarm and numpy are typed.)
"""A large sweep on a Dask cluster: each task runs one deterministic shard of the sweep.

    python python/examples/dask_sweep.py                         # a LocalCluster on this machine
    python python/examples/dask_sweep.py --steps 40 --shards 8   # 40 x 40 x 3 = 4800 runs
    python python/examples/dask_sweep.py --scheduler tcp://host:8786   # the same on a real cluster

The sweep: the quintic move of Fig. 8 over the payload mass and the servo gain, for each
feedforward correction. The design model the correction is computed from is pinned to the
paper's Table (`design_model.servo.*`, `design_model.arm.*` set in the base): without those keys
the design model is the plant itself, so every varied plant would get a correction redesigned
for it and the sweep would show no model error at all. Shard k of n is combinations k, k+n, k+2n, ... (`flexarm.sweep(..., shard=(k, n))`);
inside a task the shard runs on all the worker's cores with the GIL released, so give each
worker one thread (`threads_per_worker=1`) and as many processes as machines x cores allow.
The shards' rows are put together by their `combination` index: exactly the whole sweep's rows.
"""
import argparse
import pathlib
import time
from typing import Any, Dict, List, Optional

import numpy as np
import numpy.typing as npt

import flexarm

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"


def vary(steps: int) -> Dict[str, Any]:
    return {
        "arm.mass_kg": {"from": 0.3, "to": 1.2, "steps": steps},
        "servo.gain_per_s": {"from": 2.0, "to": 6.0, "steps": steps},
        "feedforward.correction": ["none", "simple", "full"],
    }


def nominal_base() -> flexarm.Scenario:
    """Fig. 8's scenario with the correction's design model pinned to the paper's Table."""
    fig8 = flexarm.Scenario.from_file(EXAMPLES / "fig08-quintic-full.toml")
    p = flexarm.params(flexarm.paper())
    return fig8.replace(**{
        "design_model.servo.time_constant_s": p["time_constant_s"],
        "design_model.servo.gain_per_s": p["gain_per_s"],
        "design_model.arm.mass_kg": p["mass_kg"],
        "design_model.arm.stiffness_n_per_m": p["stiffness_n_per_m"],
        "design_model.arm.damping_ratio": p["zeta_a"],
    })


def merge(parts: List[Dict[str, "npt.NDArray[Any]"]]) -> Dict[str, "npt.NDArray[Any]"]:
    """The shards' columns as one table in combination order."""
    order = np.argsort(np.concatenate([p["combination"] for p in parts]), kind="stable")
    return {c: np.concatenate([p[c] for p in parts])[order] for c in parts[0]}


def main(argv: Optional[List[str]] = None) -> Dict[str, "npt.NDArray[Any]"]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20, help="values per numeric key")
    ap.add_argument("--shards", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster processes")
    ap.add_argument("--scheduler", help="address of a running scheduler (else a LocalCluster)")
    ap.add_argument("--check", action="store_true", help="compare with a local whole sweep")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    base = nominal_base()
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
        # The scenario pickles (as its TOML text), so flexarm.sweep itself is the task.
        futures = [client.submit(flexarm.sweep, base, vary(args.steps), shard=(k, args.shards),
                                 pure=False)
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
        whole = flexarm.sweep(base, vary(args.steps))
        for c in whole:
            a, b = table[c], whole[c]
            same = np.array_equal(a, b, equal_nan=True) if a.dtype.kind == "f" else a.tolist() == b.tolist()
            assert same, c
        print("  the shards' rows are the whole sweep's rows")
    return table


if __name__ == "__main__":
    main()
