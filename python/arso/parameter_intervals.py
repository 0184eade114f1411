"""Parameter intervals of a robustness study and the cases drawn at their vertices.

:func:`relative_intervals` builds ``{name: (low, high)}`` around a chain's parameters; the
vertices (all of them up to :data:`MAX_FULL_VERTICES` parameters, a fixed subset above) are
described in ``docs/robustness.md``, "Sampling".
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .identify import chain_parameters
from .models import MassSpringChain

__all__ = ["relative_intervals"]


#: Largest number of parameters whose 2^p vertices are all evaluated.
MAX_FULL_VERTICES = 12
#: Number of vertices evaluated when p exceeds MAX_FULL_VERTICES.
VERTEX_SUBSET = 4096


def relative_intervals(chain: MassSpringChain, fraction: float = 0.1,
                       names: Sequence[str] | None = None) -> dict[str, tuple[float, float]]:
    """Intervals ``value * (1 -+ fraction)`` around a chain's parameters.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal set-up.
    fraction : float, optional
        Relative half-width, in ``(0, 1)``. Default 0.1 (±10 %).
    names : sequence of str, optional
        Parameters (see :func:`arso.identify.chain_parameters`). Default: ``m_a``, ``k_f``
        and every plant mass, stiffness and damping that is non-zero.

    Returns
    -------
    dict of str to (float, float)
        ``{name: (low, high)}``.

    Raises
    ------
    ValueError
        If ``fraction`` is not in ``(0, 1)`` or a name is unknown.
    """
    if not (math.isfinite(fraction) and 0.0 < fraction < 1.0):
        raise ValueError(f"fraction must be in (0, 1), got {fraction!r}")
    values = chain_parameters(chain)
    if names is None:
        names = [n for n, v in values.items() if v > 0.0]
    out = {}
    for n in names:
        if n not in values:
            raise ValueError(f"names: unknown parameter {n!r}; known: {', '.join(values)}")
        v = values[n]
        out[n] = (v * (1.0 - fraction), v * (1.0 + fraction))
    return out


def interval_vertices(p: int, rng: np.random.Generator) -> NDArray[np.bool_]:
    """Corners as booleans (True = high end); see ``docs/robustness.md``, "Sampling", for p > MAX_FULL_VERTICES."""
    if p <= MAX_FULL_VERTICES:
        return np.array(list(itertools.product([False, True], repeat=p)), dtype=bool).reshape(-1, p)
    rows = [np.zeros(p, dtype=bool), np.ones(p, dtype=bool)]
    for j in range(p):
        one = np.zeros(p, dtype=bool)
        one[j] = True
        rows += [one, ~one]
    seen = {r.tobytes() for r in rows}
    while len(rows) < VERTEX_SUBSET:
        r = rng.random(p) < 0.5
        if r.tobytes() not in seen:
            seen.add(r.tobytes())
            rows.append(r)
    return np.array(rows, dtype=bool)
