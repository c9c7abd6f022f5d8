"""Plot helpers (matplotlib, imported only when a plot is drawn)."""

from __future__ import annotations

from typing import Any

import numpy as np


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError("plotting needs matplotlib: pip install matplotlib") from e
    return plt


def plot_simulation(sim: Any, ax: Any = None) -> Any:
    """Command, corrected command, servo and arm tip (deg) against time (s)."""
    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 4.5))
    else:
        fig = ax.figure
    t = sim.columns["t_s"]
    ax.plot(t, sim.columns["corrected_command_deg"], color="tab:orange", label="corrected command")
    ax.plot(t, sim.columns["servo_deg"], color="tab:blue", label="servo")
    ax.plot(t, sim.columns["arm_deg"], color="tab:green", label="arm tip")
    ax.plot(t, sim.columns["command_deg"], "k--", lw=1, label="command")
    ax.set(xlabel="time [s]", ylabel="angle [deg]", title=sim.scenario.name)
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    return fig


def bode(analysis: Any, ax: Any = None, omega_rad_s: Any = None) -> Any:
    """The open loop's magnitude (dB) and phase (deg) against ω (rad/s, log axis), with the
    gain and phase crossovers the analysis found marked."""
    plt = _pyplot()
    L = analysis.open_loop
    if omega_rad_s is None:
        top = 3.0 if getattr(L, "dt", None) is None else np.log10(np.pi / L.dt * (1 - 1e-9))
        omega_rad_s = np.logspace(-1, top, 2000)
    w = np.asarray(omega_rad_s, dtype=float)
    h = L.frequency_response(w)
    if ax is None:
        fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    else:
        ax_m, ax_p = ax
        fig = ax_m.figure
    ax_m.semilogx(w, 20 * np.log10(np.abs(h)), color="tab:blue")
    ax_m.axhline(0.0, color="grey", lw=0.7)
    ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(h))), color="tab:blue")
    ax_p.axhline(-180.0, color="grey", lw=0.7)
    sampled = getattr(L, "dt", None) is not None
    margins = analysis["sampled"] if sampled else analysis
    for wc in margins.get("gain_crossovers_rad_s") or []:
        ax_m.axvline(wc, color="tab:red", lw=0.8, ls=":")
    for wp in margins.get("phase_crossovers_rad_s") or []:
        ax_p.axvline(wp, color="tab:purple", lw=0.8, ls=":")
    what = f"sampled loop at {1 / L.dt:g} Hz" if sampled else "continuous design"
    ax_m.set(ylabel="|L| [dB]", title=f"Open loop ({analysis.get('scheme')}, {what})")
    ax_p.set(xlabel="ω [rad/s]", ylabel="∠L [deg]")
    for a in (ax_m, ax_p):
        a.grid(alpha=0.3, which="both")
    return fig


def heatmap(result: Any, x: str, y: str, value: str, ax: Any = None) -> Any:
    """``value`` on the (x, y) grid of a sweep; each cell must be unique."""
    plt = _pyplot()
    for key in (x, y, value):
        if key not in result:
            raise KeyError(f"{key!r} is not a column of the sweep: {', '.join(result)}")
    xs, ys, v = (np.asarray(result[k]) for k in (x, y, value))
    ux, uy = np.unique(xs), np.unique(ys)
    if len(ux) * len(uy) != len(v) or len({(a, b) for a, b in zip(xs, ys)}) != len(v):
        raise ValueError(
            f"heatmap needs each ({x}, {y}) pair once: the sweep has {len(v)} rows over "
            f"{len(ux)} x {len(uy)} pairs (select the rows of one value of the other keys)"
        )
    grid = np.full((len(uy), len(ux)), np.nan)
    grid[np.searchsorted(uy, ys), np.searchsorted(ux, xs)] = v.astype(float)
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 5))
    else:
        fig = ax.figure
    mesh = ax.pcolormesh(ux, uy, grid, shading="nearest")
    fig.colorbar(mesh, ax=ax, label=value)
    if "stable" in result and value != "stable":
        # An unstable loop has no metrics (NaN, drawn blank): mark it.
        unstable = ~np.asarray(result["stable"], dtype=bool)
        if unstable.any():
            ax.scatter(xs[unstable], ys[unstable], marker="x", color="tab:red",
                       label="unstable (no metrics)")
            ax.legend(loc="upper right", fontsize="small")
    ax.set(xlabel=x, ylabel=y, title=value)
    return fig
