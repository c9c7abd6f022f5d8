"""flexarm: exact simulation, analysis and control design of a servo-driven flexible arm.

The Python face of the flexarm Rust library (the paper "Feedforward and Feedback Control of a
Flexible Robotic Arm"). Scenarios are the TOML files of the command-line tool; results are numpy
arrays and plain dicts with the same keys as the tool's JSON and CSV outputs.

    >>> import flexarm
    >>> sim = flexarm.simulate(flexarm.paper())          # Fig. 4, exactly
    >>> round(sim.metrics["velocity_lag_deg"], 3)
    8.745

Units: SI and radians in every argument; response columns in degrees (``*_deg``), as
``flexarm simulate`` writes ``response.csv``. Long computations release the GIL; ``sweep`` runs
on all cores.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _flexarm
from ._flexarm import Error, Scenario, ScenarioError, RESULT_COLUMNS, __version__

__all__ = [
    "Error",
    "ScenarioError",
    "Scenario",
    "Simulation",
    "Analysis",
    "OpenLoop",
    "paper",
    "simulate",
    "analyze",
    "params",
    "sweep",
    "sweep_len",
    "identify",
    "design_shaper",
    "residual_vibration",
    "RESULT_COLUMNS",
    "__version__",
]


def paper() -> Scenario:
    """The paper's apparatus (its Table) and Fig. 4's move: what ``flexarm params`` and
    ``flexarm reproduce`` use without a scenario file."""
    return Scenario.paper()


def _scenario(s: Union[Scenario, str, os.PathLike, Mapping[str, Any]]) -> Scenario:
    """A Scenario from a Scenario, a path or a dict."""
    if isinstance(s, Scenario):
        return s
    if isinstance(s, Mapping):
        return Scenario.from_dict(dict(s))
    if isinstance(s, (str, os.PathLike)):
        return Scenario.from_file(os.fspath(s))
    raise TypeError(f"expected a flexarm.Scenario, a path or a dict, not {type(s).__name__}")


class Simulation:
    """The simulated response of a scenario, as ``flexarm simulate`` computes it.

    Attributes are numpy float64 arrays, one sample per step from 0 to the duration:
    ``t_s``, ``command_deg``, ``corrected_command_deg``, ``servo_deg``, ``arm_deg``; with
    ``[hardware]`` also ``motor_deg``, ``tip_measured_deg``, ``accel_measured_deg_s2``,
    ``velocity_estimate_deg_s``, ``drive_command_deg_s`` (or ``drive_command_deg`` for a
    position drive), ``fault`` (0 none, 1 stale, 1x non-finite, 2x out of range) and
    ``saturated`` (bool). ``columns`` holds them all in ``response.csv``'s order (``saturated``
    last, which the CSV does not have); ``metrics`` is the ``metrics.json`` object.
    """

    def __init__(self, scenario: Scenario, columns: Dict[str, np.ndarray], metrics: Dict[str, Any]):
        self.scenario = scenario
        self.columns = columns
        self.metrics = metrics
        for name, values in columns.items():
            setattr(self, name, values)

    @property
    def sampled(self) -> bool:
        """Whether this is a sampled-data run (``[hardware]``)."""
        return "motor_deg" in self.columns

    def __len__(self) -> int:
        return len(self.t_s)

    def to_pandas(self):
        """The columns as a ``pandas.DataFrame`` indexed by ``t_s`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError(
                "Simulation.to_pandas() needs pandas: pip install pandas"
            ) from e
        return pd.DataFrame(self.columns).set_index("t_s")

    def __repr__(self) -> str:
        return (
            f"Simulation({self.scenario.name!r}, {len(self)} samples, "
            f"{'sampled-data' if self.sampled else 'continuous'})"
        )


def simulate(scenario: Union[Scenario, str, os.PathLike, Mapping[str, Any]]) -> Simulation:
    """Simulates a scenario exactly (the engine ``flexarm simulate`` picks: the servo loop, the
    arm-tip loop, or with ``[hardware]`` the sampled-data run of the digital controller)."""
    s = _scenario(scenario)
    columns, metrics = _flexarm.simulate(s)
    return Simulation(s, columns, metrics)


class OpenLoop:
    """A transfer function num(s)/den(s) of the continuous design (the loop L(s) at the
    scenario's gain, or the closed loop T(s)). ``num`` and ``den`` are in ascending powers of s,
    as in the scenario files and the JSON; ``to_control()`` gives python-control's
    ``TransferFunction``."""

    def __init__(self, num: Sequence[float], den: Sequence[float]):
        self.num = np.asarray(num, dtype=float)
        self.den = np.asarray(den, dtype=float)

    def to_control(self):
        """A python-control ``TransferFunction`` (descending powers, as python-control wants)."""
        try:
            import control
        except ImportError as e:
            raise ImportError("OpenLoop.to_control() needs python-control: pip install control") from e
        return control.tf(self.num[::-1].tolist(), self.den[::-1].tolist())

    def __repr__(self) -> str:
        return f"OpenLoop(num={self.num.tolist()}, den={self.den.tolist()})"


class Analysis(dict):
    """The ``flexarm analyze --json`` object of a scenario with ``[feedback]`` (a dict with the
    same keys: margins, crossovers, critical gain, closed-loop poles, Nyquist count, robustness;
    ``sampled`` with ``[hardware]``), plus ``open_loop`` and ``closed_loop`` as
    :class:`OpenLoop` objects."""

    @property
    def open_loop(self) -> OpenLoop:
        ol = self["open_loop"]
        return OpenLoop(ol["num"], ol["den"])

    @property
    def closed_loop(self) -> OpenLoop:
        cl = self["closed_loop"]
        return OpenLoop(cl["num"], cl["den"])

    def to_control(self):
        """The open loop as a python-control ``TransferFunction``."""
        return self.open_loop.to_control()


def analyze(scenario: Union[Scenario, str, os.PathLike, Mapping[str, Any]]) -> Analysis:
    """The frequency-domain analysis of the scenario's arm-tip feedback loop (``analyze --json``)."""
    return Analysis(_flexarm.analyze(_scenario(scenario)))


def params(scenario: Union[Scenario, str, os.PathLike, Mapping[str, Any], None] = None) -> Dict[str, Any]:
    """The ``flexarm params --json`` object (the paper's Table without a scenario)."""
    return _flexarm.params(paper() if scenario is None else _scenario(scenario))


def sweep(
    base: Union[Scenario, str, os.PathLike, Mapping[str, Any]],
    vary: Mapping[str, Any],
    combine: str = "grid",
    shard: Optional[Tuple[int, int]] = None,
) -> Dict[str, np.ndarray]:
    """Runs ``base`` over the values of ``vary`` as ``flexarm sweep`` does, on all cores with the
    GIL released.

    ``vary`` maps dotted scenario keys to a list of values or a range
    ``{"from": a, "to": b, "steps": n}`` (``"scale": "log"`` for log spacing), as ``[vary]`` in a
    sweep file; ``combine`` is ``"grid"`` (every combination, the last key fastest) or ``"zip"``.
    ``shard=(k, n)`` computes only combinations k, k+n, k+2n, … (0-based k < n): the n shards
    together are the whole sweep. Returns ``sweep.csv``'s columns: each varied key, the result
    columns (NaN where there is no value, e.g. an unstable loop; ``stable`` bool) and
    ``combination``, the combination's index.
    """
    s = _scenario(base)
    return _flexarm.sweep(s, dict(vary), combine, None if shard is None else tuple(shard))


def sweep_len(vary: Mapping[str, Any], combine: str = "grid") -> int:
    """How many combinations a sweep over ``vary`` has (to plan shards)."""
    return _flexarm.sweep_len(dict(vary), combine)


def identify(
    log: Union[str, os.PathLike, None] = None,
    *,
    t_s: Optional[Iterable[float]] = None,
    command_rad: Optional[Iterable[float]] = None,
    servo_rad: Optional[Iterable[float]] = None,
    arm_rad: Optional[Iterable[float]] = None,
    deflection_rad: Optional[Iterable[float]] = None,
    accel_rad_s2: Optional[Iterable[float]] = None,
    hold: str = "auto",
    max_iterations: int = 200,
    allow_poor_fit: bool = False,
) -> Dict[str, Any]:
    """Identifies the servo (τ_d, G) and the arm (ω_a, ζ_a) from a measured log, as
    ``flexarm identify`` does: either ``log``, the path of a CSV log in the CLI's format
    (degrees), or arrays in SI units (``t_s``, ``command_rad`` and at least one channel).
    Returns each estimate as ``{"value", "ci95"}`` and the fit per channel under
    ``channels[name]`` (``servo``, ``arm``, ``deflection``, ``accel``) as ``fitted_rad`` and
    ``rms_residual_rad`` (``_rad_s2`` for ``accel``). A log that does not identify the plant
    raises :class:`Error` with the reasons; with ``allow_poor_fit`` the fit is returned, each
    estimate's ``identified`` false where the log does not determine it (``ci95`` ``None``) and
    the reasons under ``not_identified``."""
    if log is not None:
        return _flexarm.identify_csv(os.fspath(log), hold, max_iterations, allow_poor_fit)
    if t_s is None or command_rad is None:
        raise TypeError("identify() needs a CSV path, or t_s and command_rad and a channel")
    channels = {
        name: np.ascontiguousarray(v, dtype=float)
        for name, v in (
            ("servo_rad", servo_rad),
            ("arm_rad", arm_rad),
            ("deflection_rad", deflection_rad),
            ("accel_rad_s2", accel_rad_s2),
        )
        if v is not None
    }
    return _flexarm.identify(
        np.ascontiguousarray(t_s, dtype=float),
        np.ascontiguousarray(command_rad, dtype=float),
        channels,
        hold,
        max_iterations,
        allow_poor_fit,
    )


def design_shaper(
    kind: str, omega_rad_s: float, damping_ratio: float, vibration_tolerance: float = 0.05
) -> Tuple[np.ndarray, np.ndarray]:
    """An input shaper from its closed form: ``(times_s, amplitudes)`` for ``kind`` one of
    ``zv``, ``zvd``, ``zvdd``, ``mzv``, ``ei``, ``2hump_ei``, ``3hump_ei`` (the ``[shaper]``
    names), designed for a mode at ``omega_rad_s`` with ``damping_ratio``."""
    return _flexarm.design_shaper(kind, float(omega_rad_s), float(damping_ratio), float(vibration_tolerance))


def residual_vibration(
    times_s: Sequence[float], amplitudes: Sequence[float], omega_rad_s: float, damping_ratio: float
) -> float:
    """The residual vibration of an impulse sequence on a mode, as a fraction of an unshaped
    step's (0 = none left)."""
    return _flexarm.residual_vibration(
        [float(t) for t in times_s], [float(a) for a in amplitudes], float(omega_rad_s), float(damping_ratio)
    )
