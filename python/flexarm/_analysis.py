"""``analyze``: the frequency-domain analysis as a dict (``flexarm analyze --json``) with its
transfer functions named for what they are."""

from __future__ import annotations

import math
from typing import Any, Dict, Optional

import numpy as np

from . import _flexarm
from ._flexarm import Error, Scenario
from ._tf import OpenLoop, SampledOpenLoop


def _polyadd(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.polynomial.polynomial.polyadd(a, b)


class Analysis(dict):  # type: ignore[type-arg]
    """The analysis of the loop a scenario closes: the ``flexarm analyze --json`` object.

    A dict with the CLI's keys (``phase_margins_deg``, ``gain_crossovers_rad_s``,
    ``gain_margins``, ``critical_gain_per_s``, ``closed_loop_poles``, ``nyquist``,
    ``sensitivity_peak``, ``delay_margins_s``, ``loop`` — ``"tip_feedback"`` or
    ``"servo_position"`` — and ``sampled`` with ``[hardware]``), equal to the CLI's JSON; the
    attributes give numpy-shaped values and the transfer functions as :class:`OpenLoop`.

    Attributes
    ----------
    open_loop : OpenLoop or SampledOpenLoop
        ``L(s)`` of the continuous design at the scenario's gain; with ``[hardware]`` the
        sampled loop ``L(z)`` (a :class:`SampledOpenLoop`, ``to_control()`` discrete with
        ``dt`` the sample time; its margins are ``self["sampled"]``).
    continuous_open_loop : OpenLoop
        ``L(s)`` of the continuous design, with ``[hardware]`` too. The transfer functions
        below are all the continuous design's.
    sensitivity : OpenLoop
        ``S = 1/(1 + L)``.
    complementary_sensitivity : OpenLoop
        ``T = L/(1 + L)`` (the JSON's ``closed_loop``; *not* command → tip when ``H ≠ 1``).
    command_to_tip : OpenLoop
        Command → arm tip, ``G C P/(1 + G C H P)`` (servo position: the position loop and arm
        times the correction filter).
    command_to_servo : OpenLoop
        Command → servo angle.
    plant, forward, feedback : OpenLoop
        ``P`` (servo and arm, without ``G``), ``C`` and ``H`` (arm-tip feedback only).
    poles : numpy.ndarray
        The closed-loop poles (complex).
    critical_gain_per_s : float
        The smallest destabilising gain; ``inf`` when no gain destabilises.

    Examples
    --------
    >>> import flexarm
    >>> a = flexarm.analyze(flexarm.paper())
    >>> a["loop"], round(a["phase_margins_deg"][0], 3)
    ('servo_position', 89.026)
    """

    _parts: Optional[Dict[str, Any]]
    _sampled: Optional[Dict[str, Any]]

    def __init__(
        self,
        data: Dict[str, Any],
        parts: Optional[Dict[str, Any]] = None,
        sampled: Optional[Dict[str, Any]] = None,
    ) -> None:
        super().__init__(data)
        self._parts = parts
        self._sampled = sampled

    def __reduce__(self) -> Any:
        return (Analysis, (dict(self), self._parts, self._sampled))

    def _tf(self, name: str, inputs: str, outputs: str) -> OpenLoop:
        if self._parts is None:
            why = (
                "the beam's modal model has no lumped plant"
                if self.get("modes")
                else "a servo-position scenario (no [feedback]) has no compensators"
            )
            raise Error(f"`{name}` is the arm-tip feedback loop's ({why})")
        num, den = self._parts[name]
        return OpenLoop(num, den, name=name, inputs=inputs, outputs=outputs)

    @property
    def open_loop(self) -> "OpenLoop | SampledOpenLoop":
        if self._sampled is not None:
            m = self._sampled
            return SampledOpenLoop(m["a"], m["b"], m["c"], m["sample_s"])
        return self.continuous_open_loop

    @property
    def continuous_open_loop(self) -> OpenLoop:
        """``L(s)`` of the continuous design (with ``[hardware]`` too)."""
        ol = self["open_loop"]
        return OpenLoop(ol["num"], ol["den"], name="open_loop", inputs="error", outputs="return")

    @property
    def sensitivity(self) -> OpenLoop:
        L = self.continuous_open_loop
        return OpenLoop(L.den, _polyadd(L.den, L.num), name="sensitivity",
                        inputs="disturbance", outputs="error")

    @property
    def complementary_sensitivity(self) -> OpenLoop:
        cl = self["closed_loop"]
        return OpenLoop(cl["num"], cl["den"], name="complementary_sensitivity",
                        inputs="reference", outputs="return")

    @property
    def closed_loop(self) -> OpenLoop:
        """Deprecated name of :attr:`complementary_sensitivity` (``L/(1 + L)``)."""
        return self.complementary_sensitivity

    def _servo_position_filter(self) -> OpenLoop:
        c = self["command_to_tip"]
        if len(c["shaper_times_s"]) > 1:
            raise Error(
                "the command passes an input shaper (a sum of delayed impulses): not a rational "
                "transfer function; `command_to_tip['plant']` and the shaper's times and "
                "amplitudes give it"
            )
        f = c["correction_filter"]
        return OpenLoop(f["num"], f["den"])

    @property
    def command_to_tip(self) -> OpenLoop:
        if self.get("loop") == "servo_position":
            p = self["command_to_tip"]["plant"]
            t = OpenLoop(p["num"], p["den"]) * self._servo_position_filter()
            return OpenLoop(t.num, t.den, "command_to_tip", "command_rad", "tip_rad")
        return self._tf("command_to_tip", "command_rad", "tip_rad")

    @property
    def command_to_servo(self) -> OpenLoop:
        if self.get("loop") == "servo_position":
            cl = self["closed_loop"]
            t = OpenLoop(cl["num"], cl["den"]) * self._servo_position_filter()
            return OpenLoop(t.num, t.den, "command_to_servo", "command_rad", "servo_rad")
        return self._tf("command_to_servo", "command_rad", "servo_rad")

    @property
    def plant(self) -> OpenLoop:
        return self._tf("plant", "servo_command", "tip_rad")

    @property
    def forward(self) -> OpenLoop:
        return self._tf("forward", "error", "forward")

    @property
    def feedback(self) -> OpenLoop:
        return self._tf("feedback", "tip_rad", "feedback")

    @property
    def poles(self) -> np.ndarray:
        return np.array([complex(re, im) for re, im in self["closed_loop_poles"]], dtype=complex)

    @property
    def critical_gain_per_s(self) -> float:
        g = self.get("critical_gain_per_s")
        return math.inf if g is None else float(g)

    def to_control(self) -> Any:
        """The open loop as a python-control system named ``open_loop`` (discrete with
        ``[hardware]``)."""
        return self.open_loop.to_control()

    def bode(self, ax: Any = None, omega_rad_s: Any = None) -> Any:
        """Draws the open loop's Bode plot (magnitude and phase; needs matplotlib).

        Returns the figure."""
        from ._plot import bode

        return bode(self, ax, omega_rad_s)

    def _summary(self) -> Dict[str, str]:
        pm = self.get("phase_margins_deg") or []
        gm = self.get("gain_margins_db") or []
        rows = {
            "loop": f"{self.get('loop')} ({self.get('scheme')})",
            "stable": str(self.get("stable")),
            "phase margins (deg)": ", ".join(f"{x:.3g}" for x in pm) or "none",
            "gain margins (dB)": ", ".join(f"{x:.3g}" for x in gm) or "none",
            "critical gain (1/s)": f"{self.critical_gain_per_s:.4g}",
        }
        if "sampled" in self:
            s = self["sampled"]
            rows["sampled loop"] = (
                f"{s['sample_rate_hz']:g} Hz, spectral radius {s['spectral_radius']:.4g}, "
                f"{'stable' if s['stable'] else 'unstable'}"
            )
        return rows

    def __repr__(self) -> str:
        rows = self._summary()
        return "Analysis(" + ", ".join(f"{k}: {v}" for k, v in rows.items()) + ")"

    def _repr_html_(self) -> str:
        from html import escape

        body = "".join(
            f"<tr><th>{escape(k)}</th><td>{escape(v)}</td></tr>" for k, v in self._summary().items()
        )
        return f'<table class="flexarm-analysis">{body}</table>'

    def _repr_pretty_(self, p: Any, cycle: bool) -> None:
        p.text("Analysis\n" + "\n".join(f"  {k}: {v}" for k, v in self._summary().items()))


def analyze(scenario: Any) -> Analysis:
    """The frequency-domain analysis of the loop a scenario closes (``flexarm analyze``).

    Parameters
    ----------
    scenario : Scenario, path or dict
        With ``[feedback]``: the arm-tip loop; without: the servo's position loop.

    Returns
    -------
    Analysis
        The CLI's JSON object, with the transfer functions as attributes.

    Raises
    ------
    flexarm.Error
        A loop that cannot be analysed (the library's message).
    """
    from ._core import _scenario

    s: Scenario = _scenario(scenario)
    return Analysis(_flexarm.analyze(s), _flexarm.loop_transfer_functions(s),
                    _flexarm.sampled_open_loop(s))
