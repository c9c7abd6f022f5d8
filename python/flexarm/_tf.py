"""Transfer functions of the continuous design: :class:`OpenLoop`."""

from __future__ import annotations

from typing import Any, Optional

import numpy as np
import numpy.typing as npt


class OpenLoop:
    """A rational transfer function ``num(s)/den(s)`` of the continuous design.

    The name is historical: besides the open loop ``L(s)`` it holds every transfer function
    :class:`Analysis` gives (the plant ``P``, the compensators ``C`` and ``H``, ``S``, ``T``,
    command → tip, command → servo).

    Parameters
    ----------
    num, den : sequence of float
        Coefficients in **ascending** powers of s (``num[i]`` multiplies ``s**i``), the order
        of the scenario files and of ``flexarm analyze --json``.
    name : str, optional
        What it is (``"open_loop"``, ``"command_to_tip"``, ...): the python-control system's
        name.
    inputs, outputs : str, optional
        The signal names of the python-control system.

    Attributes
    ----------
    num, den : numpy.ndarray
        Ascending powers of s.
    num_descending, den_descending : numpy.ndarray
        Descending powers, the order of python-control and ``scipy.signal``.

    Examples
    --------
    >>> import flexarm
    >>> L = flexarm.OpenLoop([3.4], [0.0, 1.0, 0.005], name="L")
    >>> L.den_descending.tolist()
    [0.005, 1.0, 0.0]
    """

    def __init__(
        self,
        num: npt.ArrayLike,
        den: npt.ArrayLike,
        name: Optional[str] = None,
        inputs: Optional[str] = None,
        outputs: Optional[str] = None,
    ) -> None:
        self.num = np.asarray(num, dtype=float)
        self.den = np.asarray(den, dtype=float)
        self.name = name
        self.inputs = inputs
        self.outputs = outputs

    @property
    def num_descending(self) -> np.ndarray:
        """The numerator in descending powers of s (python-control, scipy)."""
        return self.num[::-1].copy()

    @property
    def den_descending(self) -> np.ndarray:
        """The denominator in descending powers of s (python-control, scipy)."""
        return self.den[::-1].copy()

    def __call__(self, s: Any) -> Any:
        """The value at complex ``s`` (scalar or array): ``num(s)/den(s)``."""
        return np.polyval(self.num_descending, s) / np.polyval(self.den_descending, s)

    def frequency_response(self, omega_rad_s: Any) -> np.ndarray:
        """The complex response at the angular frequencies ``omega_rad_s`` (rad/s)."""
        return np.asarray(self(1j * np.asarray(omega_rad_s, dtype=float)))

    def poles(self) -> np.ndarray:
        """The roots of the denominator (complex array)."""
        return np.roots(self.den_descending).astype(complex)

    def zeros(self) -> np.ndarray:
        """The roots of the numerator (complex array)."""
        return np.roots(self.num_descending).astype(complex)

    def __mul__(self, other: "OpenLoop") -> "OpenLoop":
        """The series connection (polynomial products, no cancellation)."""
        if not isinstance(other, OpenLoop):
            return NotImplemented
        return OpenLoop(
            np.polynomial.polynomial.polymul(self.num, other.num),
            np.polynomial.polynomial.polymul(self.den, other.den),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OpenLoop):
            return NotImplemented
        return np.array_equal(self.num, other.num) and np.array_equal(self.den, other.den)

    __hash__ = None  # type: ignore[assignment]

    def to_control(self) -> Any:
        """A python-control ``TransferFunction`` (descending powers), named.

        Returns
        -------
        control.TransferFunction
            With ``name``, ``inputs`` and ``outputs`` set when known.

        Raises
        ------
        ImportError
            Without python-control (``pip install control``).
        """
        try:
            import control
        except ImportError as e:
            raise ImportError(
                "OpenLoop.to_control() needs python-control: pip install control"
            ) from e
        kw = {}
        if self.name:
            kw["name"] = self.name
        if self.inputs:
            kw["inputs"] = self.inputs
        if self.outputs:
            kw["outputs"] = self.outputs
        return control.tf(self.num_descending.tolist(), self.den_descending.tolist(), **kw)

    def to_scipy(self) -> Any:
        """A ``scipy.signal.TransferFunction`` (descending powers; needs scipy)."""
        try:
            from scipy import signal
        except ImportError as e:
            raise ImportError("OpenLoop.to_scipy() needs scipy: pip install scipy") from e
        return signal.TransferFunction(self.num_descending, self.den_descending)

    def __repr__(self) -> str:
        label = f"{self.name}: " if self.name else ""
        return (
            f"OpenLoop({label}degree {len(self.num) - 1}/{len(self.den) - 1}, "
            f"num={np.array2string(self.num, precision=4)}, "
            f"den={np.array2string(self.den, precision=4)} (ascending powers of s))"
        )


class SampledOpenLoop:
    """The sampled loop of a ``[hardware]`` scenario, opened at the drive command.

    ``z[k+1] = A z[k] + B u[k]``, return ``−C z[k]``: ``L(z) = −C (zI − A)⁻¹ B`` with
    ``z = e^{jωT}``, the loop whose margins ``analyze`` reports under ``sampled`` (the digital
    controller, its converters and the one-tick delay included).

    Attributes
    ----------
    a, b, c : numpy.ndarray
        ``A`` (n × n), ``B`` (n), ``C`` (n).
    dt : float
        The sample time T (s).
    """

    def __init__(self, a: npt.ArrayLike, b: npt.ArrayLike, c: npt.ArrayLike, dt: float) -> None:
        self.a = np.asarray(a, dtype=float)
        self.b = np.asarray(b, dtype=float)
        self.c = np.asarray(c, dtype=float)
        self.dt = float(dt)
        self.name = "open_loop"

    def frequency_response(self, omega_rad_s: Any) -> np.ndarray:
        """``L(e^{jωT})`` at the angular frequencies ``omega_rad_s`` (rad/s)."""
        w = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        n = self.a.shape[0]
        out = np.empty(w.shape, dtype=complex)
        for i, wi in enumerate(w):
            z = np.exp(1j * wi * self.dt)
            out[i] = -self.c @ np.linalg.solve(z * np.eye(n) - self.a, self.b)
        return out

    def to_control(self) -> Any:
        """A discrete python-control ``StateSpace`` ``ss(A, B, −C, 0, dt=T)``, named."""
        try:
            import control
        except ImportError as e:
            raise ImportError(
                "SampledOpenLoop.to_control() needs python-control: pip install control"
            ) from e
        return control.ss(self.a, self.b.reshape(-1, 1), -self.c.reshape(1, -1), 0.0,
                          dt=self.dt, name="open_loop", inputs="drive_command",
                          outputs="return")

    def __repr__(self) -> str:
        return f"SampledOpenLoop({self.a.shape[0]} states, dt={self.dt:g} s)"
