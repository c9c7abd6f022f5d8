# %% [markdown]
# # The paper's Fig. 8 from Python
#
# The quintic move (45 deg in 1.75 s) with the **full correction** (Eqs. 15-16): the command is
# passed through the inverse of servo and arm, so that the arm's tip follows the quintic
# exactly (in the model). The scenario is `examples/fig08-quintic-full.toml`, the one
# `flexarm reproduce` draws as Fig. 8. Run it as a script or cell by cell (`# %%`) in Jupyter
# or VS Code:
#
#     python python/examples/paper.py [OUT_DIR]      # writes OUT_DIR/fig08.png (default: .)

# %%
import pathlib
import sys

import numpy as np

import flexarm

HERE = pathlib.Path(__file__).resolve().parent
EXAMPLES = HERE.parents[1] / "examples"
out_dir = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(".")

# %% The scenario, and what follows from the apparatus
fig8 = flexarm.Scenario.from_file(EXAMPLES / "fig08-quintic-full.toml")
p = flexarm.params(fig8)
print(f"{fig8.name}: omega_a = {p['omega_a_hz']:.3f} Hz, zeta_d = {p['zeta_d']:.3f}")

# %% Simulate exactly: with the full correction, and the same move without it
full = flexarm.simulate(fig8)
none = flexarm.simulate(
    flexarm.Scenario.from_toml(fig8.to_toml().replace('correction = "full"', 'correction = "none"'))
)
for label, sim in (("full", full), ("none", none)):
    m = sim.metrics
    print(f"  {label:>4}: residual vibration {m['residual_vibration_deg']:.4f} deg, "
          f"largest tracking error {m['max_tracking_error_deg']:.3f} deg")

# The corrected command leads the quintic and jumps where the quintic's jerk jumps: at t = 0
# (the first sample is the value just after the jump, from 0 before it) and at 1.75 s (the
# sample at 1.75 s is again the value after the jump).
k = int(round(1.75 / (full.t_s[1] - full.t_s[0])))
lead_deg = full.corrected_command_deg - full.command_deg
print(f"  corrected command: jumps by {full.corrected_command_deg[0]:.2f} deg at t = 0, "
      f"peaks at {full.corrected_command_deg.max():.2f} deg, leads the quintic by up to "
      f"{lead_deg.max():.2f} deg, and drops by "
      f"{full.corrected_command_deg[k - 1] - full.corrected_command_deg[k]:.2f} deg at 1.75 s")
# The arm tip follows the quintic to the simulation's accuracy.
print(f"  |arm - command| <= {np.max(np.abs(full.arm_deg - full.command_deg)):.2e} deg")

# %% Plot (matplotlib, if installed)
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plot (pip install matplotlib)")
    sys.exit(0)

fig, ax = plt.subplots(figsize=(8, 4.5), dpi=120)
# The corrected command is 0 before t = 0: draw its jump there from (0, 0).
ax.plot(np.r_[0.0, full.t_s], np.r_[0.0, full.corrected_command_deg], color="tab:orange",
        label="corrected command")
ax.plot(full.t_s, full.servo_deg, color="tab:blue", label="servo")
ax.plot(full.t_s, full.arm_deg, color="tab:green", label="arm tip")
ax.plot(none.t_s, none.arm_deg, color="tab:green", alpha=0.35, label="arm tip, no correction")
# On top: the arm tip follows the desired quintic to within 1e-5 deg.
ax.plot(full.t_s, full.command_deg, "k--", lw=1, zorder=5, label="desired (quintic)")
ax.axhline(45.0, color="grey", lw=0.5)
ax.set(xlabel="time [s]", ylabel="angle [deg]", xlim=(0, 3.5),
       title="Fig. 8: quintic with full correction (model prediction)")
ax.grid(alpha=0.3)
ax.legend(loc="lower right")
fig.tight_layout()
out_dir.mkdir(parents=True, exist_ok=True)
png = out_dir / "fig08.png"
fig.savefig(png)
print(f"wrote {png}")
