"""Parameter names of a chain: :func:`chain_parameters` reads them, :func:`with_parameters` replaces some."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from .models import MassSpringChain

__all__ = ["chain_parameters", "with_parameters"]


def parameter_unit(name: str) -> str:
    """SI unit of a parameter named as :func:`chain_parameters` names it ("" for another name)."""
    return "N/A" if name == "k_f" else {"m": "kg", "k": "N/m", "c": "N s/m"}.get(name[0], "")


def chain_parameters(chain: MassSpringChain) -> dict[str, float]:
    """All physical parameters of a chain by name.

    Names: ``"m_a"`` (actuator mass), ``"k_f"`` (force constant), ``"m1" .. "mN"`` (plant
    masses), ``"k0" .. "k{N-1}"`` and ``"c0" .. "c{N-1}"`` (spring and damper ``j`` joins
    body ``j`` to body ``j+1``, body 0 being the actuator), ``"k_g"``, ``"c_g"`` (last mass to
    ground).

    Parameters
    ----------
    chain : MassSpringChain
        The set-up.

    Returns
    -------
    dict of str to float
        Parameter values in SI units (kg, N/A, N/m, N s/m), in the order above.

    Raises
    ------
    TypeError
        If ``chain`` is not a :class:`~arso.models.MassSpringChain`.
    """
    if not isinstance(chain, MassSpringChain):
        raise TypeError(f"chain must be a MassSpringChain, got {type(chain).__name__}")
    out = {"m_a": chain.actuator_mass, "k_f": chain.force_constant}
    out.update({f"m{j + 1}": m for j, m in enumerate(chain.masses)})
    out.update({f"k{j}": k for j, k in enumerate(chain.stiffness)})
    out.update({f"c{j}": c for j, c in enumerate(chain.damping)})
    out["k_g"] = chain.ground_stiffness
    out["c_g"] = chain.ground_damping
    return out


def with_parameters(chain: MassSpringChain, values: Mapping[str, float]) -> MassSpringChain:
    """A copy of ``chain`` with some parameters replaced.

    Parameters
    ----------
    chain : MassSpringChain
        The set-up to start from.
    values : mapping of str to float
        New values by the names of :func:`chain_parameters`.

    Returns
    -------
    MassSpringChain
        The modified chain (validated by its constructor).

    Raises
    ------
    TypeError
        If ``chain`` is not a :class:`~arso.models.MassSpringChain`.
    ValueError
        If a name is unknown or a value is invalid for the chain.
    """
    known = chain_parameters(chain)
    for name in values:
        if name not in known:
            raise ValueError(f"values: unknown parameter {name!r}; known: {', '.join(known)}")
    n = chain.nmasses
    p = {**known, **{k: float(v) for k, v in values.items()}}
    return replace(
        chain,
        actuator_mass=p["m_a"],
        force_constant=p["k_f"],
        masses=tuple(p[f"m{j + 1}"] for j in range(n)),
        stiffness=tuple(p[f"k{j}"] for j in range(n)),
        damping=tuple(p[f"c{j}"] for j in range(n)),
        ground_stiffness=p["k_g"],
        ground_damping=p["c_g"],
    )
