"""``sweep``: a base scenario over the values of some keys, on all cores, as columns."""

from __future__ import annotations

import numbers
from typing import Any, Dict, Mapping, Optional, Tuple

import numpy as np

from . import _flexarm
from ._core import ProgressLike, ScenarioLike, _progress, _scenario, _shard


class SweepResult(dict):  # type: ignore[type-arg]
    """The columns of ``sweep.csv``: a dict of str → numpy array, in the CSV's order.

    Each varied key (float64; int64 when every value given is an integer; str for text), the
    result columns (``flexarm.RESULT_COLUMNS``: float64 with NaN where there is no value, e.g.
    the metrics of an unstable loop; ``stable`` bool) and ``combination`` (int64).
    """

    varied: Tuple[str, ...]
    #: The design-model rule the sweep applied: ``"nominal"`` (every combination designed for
    #: the base scenario's design model) or ``"follows_plant"`` (redesigned for each plant).
    design_model: str

    def __init__(
        self,
        columns: Dict[str, np.ndarray],
        varied: Tuple[str, ...],
        design_model: str = "nominal",
    ) -> None:
        super().__init__(columns)
        self.varied = varied
        self.design_model = design_model

    def __reduce__(self) -> Any:
        return (SweepResult, (dict(self), self.varied, self.design_model))

    def __len__(self) -> int:
        """The number of keys (columns), as a dict."""
        return dict.__len__(self)

    @property
    def rows(self) -> int:
        """The number of combinations computed."""
        return len(self["combination"])

    def to_pandas(self) -> Any:
        """The columns as a ``pandas.DataFrame`` indexed by ``combination`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("SweepResult.to_pandas() needs pandas: pip install pandas") from e
        return pd.DataFrame(dict(self)).set_index("combination")

    def heatmap(self, x: str, y: str, value: str, ax: Any = None) -> Any:
        """Draws ``value`` over the grid of the varied keys ``x`` and ``y`` (needs matplotlib;
        each (x, y) cell must occur once: fix the other keys first). Returns the figure."""
        from ._plot import heatmap

        return heatmap(self, x, y, value, ax)

    def __repr__(self) -> str:
        return (
            f"SweepResult({self.rows} combinations over {', '.join(self.varied)}; "
            f"design model {self.design_model})"
        )

    def _repr_pretty_(self, p: Any, cycle: bool) -> None:
        p.text(repr(self))


def _all_integers(values: Any) -> bool:
    if not isinstance(values, (list, tuple)) or not values:
        return False
    return all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in values)


def sweep(
    base: ScenarioLike,
    vary: Mapping[str, Any],
    combine: str = "grid",
    shard: Optional[Tuple[int, int]] = None,
    progress: ProgressLike = None,
    design_model: str = "nominal",
) -> SweepResult:
    """Runs ``base`` over the values of ``vary`` as ``flexarm sweep`` does.

    On all cores with the GIL released, in chunks: Ctrl-C raises ``KeyboardInterrupt`` within
    a chunk's time, and ``progress`` is called between chunks.

    Parameters
    ----------
    base : Scenario, path or dict
    vary : dict
        Dotted scenario key → list of values, or a range ``{"from": a, "to": b, "steps": n}``
        (``"scale": "log"`` for log spacing), as ``[vary]`` in a sweep file.
    design_model : {"nominal", "follows_plant"}
        What varying a plant key (``servo.*``, ``arm.*``) does to the model the correction,
        the shaper's design point and the board's controller are designed from, as a sweep
        file's ``design_model``. ``"nominal"`` (the default): every combination is designed
        for the base scenario's design model, so a plant sweep measures robustness.
        ``"follows_plant"``: the design-model keys the base does not set take each
        combination's plant values (redesigned for every plant). Varied ``design_model.*``
        keys set it either way. The rule applied is ``result.design_model``
        (docs/sweeps.md).
    combine : {"grid", "zip"}
        Every combination (the last key fastest), or the lists side by side.
    shard : (int, int), optional
        ``(k, n)``: only combinations k, k+n, k+2n, … (0 <= k < n); the n shards together
        are the whole sweep.
    progress : callable(done, total), True or None
        Called after each chunk; ``True`` shows a tqdm bar (needs tqdm).

    Returns
    -------
    SweepResult
        ``sweep.csv``'s columns.

    Raises
    ------
    flexarm.ScenarioError
        An invalid value, located at ``vary.KEY``.
    flexarm.Error
        An invalid shard.
    TypeError
        A shard that is not a pair of whole numbers.
    KeyboardInterrupt
        Ctrl-C during the sweep.
    """
    s = _scenario(base)
    k_n = _shard(shard)
    vary = dict(vary)
    callback, bar = _progress(progress, 0)
    if bar is not None:
        total = _flexarm.sweep_len(vary, combine)
        bar.total = total if k_n is None else len(range(k_n[0], total, k_n[1]))
    try:
        cols = _flexarm.sweep(s, vary, combine, k_n, callback, design_model)
    finally:
        if bar is not None:
            bar.close()
    for key, values in vary.items():
        if _all_integers(values):
            cols[key] = cols[key].astype(np.int64)
    rule = str(cols.pop("design_model"))
    return SweepResult(cols, tuple(vary), rule)


def sweep_len(vary: Mapping[str, Any], combine: str = "grid") -> int:
    """How many combinations a sweep over ``vary`` has (to plan shards)."""
    return _flexarm.sweep_len(dict(vary), combine)
