"""``identify``: the servo and the arm from a measured log (a CSV file or numpy arrays), and the
identified scenario."""

from __future__ import annotations

import math
import os
import re
from typing import Any, Dict, Optional, Tuple

import numpy as np

from . import _flexarm
from ._core import ScenarioLike, _scenario
from ._flexarm import Error, Scenario

#: The log's column names (degrees) and the array arguments (SI) they stand for.
_ARRAY_OF_COLUMN = {
    "t_s": "t_s",
    "command_deg": "command_rad",
    "corrected_command_deg": "command_rad",
    "servo_deg": "servo_rad",
    "arm_deg": "arm_rad",
    "deflection_deg": "deflection_rad",
    "accel_deg_s2": "accel_rad_s2",
}
_CHANNELS = ("servo_rad", "arm_rad", "deflection_rad", "accel_rad_s2")


def _speak_arrays(text: str) -> str:
    """A message of the log reader in terms of the array arguments: `log row R, column C
    (`servo_deg`)` becomes `servo_rad[R - 2]`, the column names the argument names."""

    def row(m: "re.Match[str]") -> str:
        name = _ARRAY_OF_COLUMN.get(m.group(2), m.group(2))
        return f"`{name}[{int(m.group(1)) - 2}]`"

    text = re.sub(r"log row (\d+), column \d+ \(`(\w+)`\)", row, text)
    for col, arr in _ARRAY_OF_COLUMN.items():
        text = re.sub(rf"\b{col}\b", arr, text)
    return text


def _arrays(t_s: Any, command_rad: Any, channels: Dict[str, Any]) -> Tuple[np.ndarray, np.ndarray, Dict[str, np.ndarray]]:
    """The arrays as contiguous float64 vectors, checked: 1-D, the same length, finite, time
    strictly increasing — each refusal naming the array and the index."""
    named = {"t_s": t_s, "command_rad": command_rad, **channels}
    out: Dict[str, np.ndarray] = {}
    for name, v in named.items():
        try:
            a = np.ascontiguousarray(v, dtype=float)
        except (TypeError, ValueError) as e:
            raise TypeError(f"`{name}` must be an array of numbers: {e}") from None
        if a.ndim != 1:
            raise Error(f"invalid `{name}`: must be 1-D, not of shape {a.shape}")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise Error(f"invalid `{name}[{bad[0]}]`: {a[bad[0]]} is not a finite number")
        out[name] = a
    n = len(out["t_s"])
    for name, a in out.items():
        if len(a) != n:
            raise Error(f"invalid `{name}`: {len(a)} samples, but `t_s` has {n}")
    steps = np.flatnonzero(np.diff(out["t_s"]) <= 0)
    if steps.size:
        k = steps[0] + 1
        raise Error(
            f"invalid `t_s[{k}]`: time must increase strictly: {out['t_s'][k]} s follows "
            f"{out['t_s'][k - 1]} s"
        )
    t = out.pop("t_s")
    u = out.pop("command_rad")
    return t, u, out


def _identified_scenario(result: Dict[str, Any], base: Scenario) -> Scenario:
    """``base`` with ``name``, ``[servo]`` and (when the log determines it) ``[arm]`` replaced,
    as ``flexarm identify`` writes ``identified.toml``: the arm in its modal form
    (``natural_frequency_hz``, ``damping_ratio``) with the base's mass."""
    changes: Dict[str, Any] = {
        "name": f"Identified ({base.name})",
        "servo": {
            "time_constant_s": result["time_constant_s"]["value"],
            "gain_per_s": result["gain_per_s"]["value"],
        },
    }
    w, z = result["omega_a_rad_s"], result["damping_ratio"]
    if w is not None and z is not None:
        changes["arm"] = {
            "natural_frequency_hz": w["value"] / (2.0 * math.pi),
            "damping_ratio": z["value"],
            "mass_kg": _flexarm.params(base)["mass_kg"],
        }
    return base.replace(**changes)


def identify(
    log: "str | os.PathLike[str] | None" = None,
    *,
    t_s: Any = None,
    command_rad: Any = None,
    servo_rad: Any = None,
    arm_rad: Any = None,
    deflection_rad: Any = None,
    accel_rad_s2: Any = None,
    hold: str = "auto",
    max_iterations: int = 200,
    base: Optional[ScenarioLike] = None,
    allow_poor_fit: bool = False,
) -> Dict[str, Any]:
    """Identifies the servo (τ_d, G) and the arm (ω_a, ζ_a) from a measured log.

    Parameters
    ----------
    log : path, optional
        A CSV log in ``flexarm identify``'s format (degrees). Either this or the arrays.
    t_s, command_rad : array_like, optional
        Time (s, strictly increasing) and the command the servo received (rad).
    servo_rad, arm_rad, deflection_rad, accel_rad_s2 : array_like, optional
        The measured channels (SI), at least one.
    hold : {"auto", "linear", "zoh"}
        How the command is read between samples.
    max_iterations : int
        Of each Levenberg-Marquardt fit.
    base : Scenario, path or dict, optional
        The scenario the identified one is based on (default: the paper's).
    allow_poor_fit : bool
        Return a fit the log does not determine instead of raising: each estimate's
        ``identified`` is then ``False`` where the log does not determine it (``ci95``
        ``None``), the reasons are under ``not_identified`` and ``scenario`` is ``None``.

    Returns
    -------
    dict
        ``time_constant_s``, ``gain_per_s``, ``omega_a_rad_s``, ``damping_ratio`` as
        ``{"value", "ci95", "identified"}`` (``ci95`` ``None`` when undetermined),
        ``not_identified`` (the reasons, empty for an identified plant), ``channels[name]`` with
        ``fitted_rad`` and ``rms_residual_rad`` (``_rad_s2`` for ``accel``), ``notes``,
        ``initial``, ``iterations``, ``termination``, and ``scenario``: the identified
        :class:`Scenario` (``base`` with ``[servo]`` and ``[arm]`` replaced).

    Raises
    ------
    flexarm.Error
        A bad log (naming the array and index, or the CSV row and column), a fit that fails,
        a log that does not identify the plant (a parameter at a bound or at its start, a
        residual far above the log's noise, too little excitation: the message says which and
        what to record instead) unless ``allow_poor_fit``, an unknown ``hold``.
    TypeError
        Both a path and arrays, or neither.
    FileNotFoundError
        A log path that does not exist.
    """
    arrays = {"servo_rad": servo_rad, "arm_rad": arm_rad, "deflection_rad": deflection_rad,
              "accel_rad_s2": accel_rad_s2}
    given = [k for k, v in {"t_s": t_s, "command_rad": command_rad, **arrays}.items() if v is not None]
    b = Scenario.paper() if base is None else _scenario(base)
    if log is not None:
        if given:
            raise TypeError(
                f"identify() takes a CSV path or arrays, not both (got the path and {', '.join(given)})"
            )
        result = _flexarm.identify_csv(os.fspath(log), hold, max_iterations, allow_poor_fit)
    else:
        if t_s is None or command_rad is None:
            raise TypeError("identify() needs a CSV path, or t_s and command_rad and a channel")
        channels = {k: v for k, v in arrays.items() if v is not None}
        if not channels:
            raise TypeError(
                "identify() needs a measured channel: servo_rad, arm_rad, deflection_rad or "
                "accel_rad_s2"
            )
        t, u, cols = _arrays(t_s, command_rad, channels)
        try:
            result = _flexarm.identify(t, u, cols, hold, max_iterations, allow_poor_fit)
        except Error as e:
            if isinstance(e, _flexarm.ScenarioError):
                raise
            raise Error(_speak_arrays(str(e))) from None
        result["notes"] = [_speak_arrays(n) for n in result["notes"]]
    # A scenario from estimates the log does not determine would be a confident wrong answer.
    result["scenario"] = None if result["not_identified"] else _identified_scenario(result, b)
    return result
