"""Hypothesis strategies and settings shared by the property tests of several modules.

Valid draws are physically sensible (chains, stable pole sets, well-scaled observers);
the property tests check that results have the right shapes, are finite and keep the
function's promise, and that invalid input raises an error naming the argument.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import arso



def example_count(n: int) -> int:
    """``n`` examples scaled by the loaded profile: ``n`` under hypothesis's default
    ``max_examples`` of 100 (and CI's profile), ``EXPLORE_FACTOR`` times ``n`` under ``explore``
    (tests/conftest.py).

    An explicit ``max_examples`` overrides the profile's, so every count goes through here."""
    return max(1, n * settings.default.max_examples // 100)


# Example counts: FAST for properties that design or run something, QUICK for cheap checks.
FAST = settings(max_examples=example_count(40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
QUICK = settings(max_examples=example_count(60), deadline=None, suppress_health_check=[HealthCheck.too_slow])
FILTER_BANDWIDTH = 628.0  # default DOB and RFOB bandwidth, rad/s
SAMPLE_TIMES = st.sampled_from([1e-4, 2.5e-4, 1e-3])
LAYOUTS = ["C", "F", "strided", "readonly", "list"]


def finite(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def physical_chains(draw: st.DrawFn, max_n: int = 3) -> arso.MassSpringChain:
    """Physically sensible chains: masses 10-100 g, springs 50-2000 N/m, dampers 0-0.5 N s/m."""
    n = draw(st.integers(1, max_n))
    return arso.MassSpringChain(
        draw(finite(0.02, 0.2)), draw(finite(1.0, 10.0)),
        draw(st.lists(finite(0.01, 0.1), min_size=n, max_size=n)),
        draw(st.lists(finite(50.0, 2000.0), min_size=n, max_size=n)),
        draw(st.lists(finite(0.0, 0.5), min_size=n, max_size=n)),
        ground_stiffness=draw(st.sampled_from([0.0, 100.0])),
        ground_damping=draw(st.sampled_from([0.0, 0.1])),
    )


@st.composite
def stable_pole_sets(draw: st.DrawFn, count: int, top: float = 1500.0) -> tuple[str, list[complex]]:
    """Stable continuous pole sets in rad/s, all of modulus <= ``top``: one repeated real
    pole, distinct real poles a factor r >= 1.3 apart, or complex pairs r apart.

    Clusters closer than a factor 1.3 are the caveat documented in ``arso.placement``, where even
    the centroid of a cluster is not defined."""
    kind = draw(st.sampled_from(["repeated", "distinct", "complex"]))
    r = draw(finite(1.3, 1.6))
    if kind == "repeated":
        return kind, [-draw(finite(50.0, top))] * count
    if kind == "distinct":
        base = draw(finite(30.0, max(30.0, top / r ** (count - 1))))
        return kind, [complex(-base * r**j) for j in range(count)]
    pairs = count // 2
    base = draw(finite(30.0, max(30.0, top / (1.2 * r ** max(pairs - 1, 0)))))
    ratio = draw(finite(0.1, 0.6))  # imaginary / real part
    out: list[complex] = []
    for j in range(pairs):
        out += [complex(-base * r**j, ratio * base * r**j), complex(-base * r**j, -ratio * base * r**j)]
    if count % 2:
        out.append(complex(-base * r**pairs))
    return kind, out


def relayout(a: np.ndarray, layout: str) -> Any:
    """Same values, another memory layout (or a nested list)."""
    if layout == "C":
        return np.ascontiguousarray(a)
    if layout == "F":
        return np.asfortranarray(a)
    if layout == "strided":
        big = np.repeat(a, 2, axis=0)
        return big[::2]
    if layout == "readonly":
        b = np.array(a)
        b.setflags(write=False)
        return b
    return a.tolist()
