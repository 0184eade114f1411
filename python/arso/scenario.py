"""One simulated experiment: the scenario (true plant, drive, sensing), the record of what
happened, and the parameter mismatch drawn for the true plant.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arso._common import FloatArray, check_plausible_sample_time
from arso.models import MassSpringChain
from arso.reference_motion import Reference, multisine

__all__ = ["Scenario", "Record", "perturb"]


@dataclass(frozen=True)
class Scenario:
    """One simulated experiment: what the true plant is like and how it is driven and sensed.

    Parameters
    ----------
    name : str, optional
        Label used in tables and plot titles. By default it says how the experiment departs
        from the nominal one: ``"nominal"`` when it does not, otherwise the departures, e.g.
        ``"mismatch ±10%, current noise 0.01 A"`` (:meth:`with_` keeps such a label up to
        date). ``"nominal"`` given with a departure is refused.
    reference : Reference
        Motion imposed on the actuator.
    duration : float
        Simulated time, s.
    sample_time : float
        Controller and estimator sample time ``Ts``, s.
    mismatch : float
        True parameters (every mass, spring, damper, actuator mass and force constant) are
        the nominal ones times ``1 + U(−mismatch, mismatch)``, drawn with ``seed``.
    viscous_friction : float
        Unmodelled viscous friction on the actuator, N s/m.
    coulomb_friction : float
        Unmodelled Coulomb friction on the actuator, N (smoothed over 1 mm/s).
    current_noise : float
        Standard deviation of white noise added by the current loop to the applied
        current, A (the estimators see the command).
    encoder_resolution : float
        Encoder quantum, m (0 for none).
    initial_offset : float
        Initial displacement of the plant masses from rest, m (mass ``j`` starts at
        ``offset · j / N``; the estimators start at zero).
    fade_in : float
        The reference is faded in over this time (raised cosine), s, so the loop does
        not start with a velocity step.
    seed : int
        Seed of the parameter draw and the noise.
    """

    name: str = ""
    reference: Reference = field(default_factory=lambda: multisine([0.004, 0.0015, 0.0005], [1.5, 6.0, 17.0]))
    duration: float = 2.0
    sample_time: float = 1e-3
    mismatch: float = 0.0
    viscous_friction: float = 0.0
    coulomb_friction: float = 0.0
    current_noise: float = 0.0
    encoder_resolution: float = 1e-6
    initial_offset: float = 0.0
    fade_in: float = 0.1
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("duration", "sample_time"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        check_plausible_sample_time(self.sample_time, "sample_time")
        if self.duration < self.sample_time:
            raise ValueError(f"duration must be at least one sample_time ({self.sample_time:g} s), got "
                             f"{self.duration:g} s: the record would have no samples")
        for name in ("mismatch", "viscous_friction", "fade_in", "coulomb_friction", "current_noise", "encoder_resolution"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {value}")
        if self.mismatch >= 1:
            raise ValueError(f"mismatch must be < 1 (a relative error), got {self.mismatch}")
        if not math.isfinite(self.initial_offset):
            raise ValueError(f"initial_offset must be finite, got {self.initial_offset}")
        label = describe(self)
        if not self.name:
            object.__setattr__(self, "name", label)
        elif self.name == NOMINAL and label != NOMINAL:
            raise ValueError(f"a scenario with {label} is not nominal: give it another name, or leave name out "
                             f"for {label!r}")

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``dataclasses.replace``).

        A name that described the departures (the default) is made anew for the copy, so
        ``Scenario().with_(mismatch=0.1).name`` is ``"mismatch ±10%"``; a name of one's own
        is kept unless ``name`` is among the changes.

        Parameters
        ----------
        **changes
            Field names and new values.

        Returns
        -------
        Scenario
        """
        if "name" not in changes and self.name == describe(self):
            changes["name"] = ""
        return dataclasses.replace(self, **changes)


#: Name of a scenario without departures from the nominal experiment.
NOMINAL = "nominal"


def describe(scenario: Scenario) -> str:
    """How ``scenario`` departs from the nominal experiment (a plant that is its model, no
    friction, no current noise, starting at rest), or ``"nominal"``; motion, duration,
    sample time, encoder, fade-in and seed are the experiment's settings, not departures."""
    departures = [
        (scenario.mismatch, f"mismatch ±{100 * scenario.mismatch:g}%"),
        (scenario.viscous_friction, f"viscous friction {scenario.viscous_friction:g} N s/m"),
        (scenario.coulomb_friction, f"Coulomb friction {scenario.coulomb_friction:g} N"),
        (scenario.current_noise, f"current noise {scenario.current_noise:g} A"),
        (scenario.initial_offset, f"initial offset {scenario.initial_offset:g} m"),
    ]
    return ", ".join(text for value, text in departures if value != 0) or NOMINAL


@dataclass(frozen=True)
class Record:
    """What happened in one simulated experiment.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample instants, s.
    x_true : ndarray, shape (n, 2N+2)
        True full state ``[x_a, v_a, x_1, v_1, ...]`` at the sample instants.
    x_encoder : ndarray, shape (n,)
        Quantised encoder reading, m.
    i_command : ndarray, shape (n,)
        Current commanded at each sample (held), A: what the estimators receive.
    i_applied : ndarray, shape (n,)
        Current actually applied over each interval, A.
    f_reac : ndarray, shape (n,)
        True reaction force of the plant on the actuator at the sample instants, N.
    reference : ndarray, shape (n,)
        Reference position, m.
    true_chain : MassSpringChain
        The plant that was simulated (nominal with the scenario's mismatch).
    scenario : Scenario
        The scenario.
    """

    t: FloatArray
    x_true: FloatArray
    x_encoder: FloatArray
    i_command: FloatArray
    i_applied: FloatArray
    f_reac: FloatArray
    reference: FloatArray
    true_chain: MassSpringChain
    scenario: Scenario

    @property
    def plant_states(self) -> FloatArray:
        """True plant states ``[x_1, v_1, ...]``, shape (n, 2N)."""
        return self.x_true[:, 2:]


def perturb(chain: MassSpringChain, mismatch: float, rng: np.random.Generator) -> MassSpringChain:
    """Every physical parameter times ``1 + U(−mismatch, mismatch)``.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal parameters.
    mismatch : float
        Relative half-width of the uniform draw, in [0, 1).
    rng : numpy.random.Generator
        Source of the draw.

    Returns
    -------
    MassSpringChain
        The perturbed chain (the same object when ``mismatch`` is 0).
    """
    if mismatch == 0:
        return chain

    def draw(values: Sequence[float]) -> tuple[float, ...]:
        return tuple(float(v * (1 + rng.uniform(-mismatch, mismatch))) for v in values)

    (ma, kf) = draw([chain.actuator_mass, chain.force_constant])
    return MassSpringChain(
        ma, kf, draw(chain.masses), draw(chain.stiffness), draw(chain.damping),
        ground_stiffness=draw([chain.ground_stiffness])[0], ground_damping=draw([chain.ground_damping])[0],
    )


def seeded_plant(chain: MassSpringChain, scenario: Scenario) -> tuple[MassSpringChain, np.random.Generator]:
    """The scenario's true plant (its mismatch drawn first from its seed) and the generator,
    which goes on to draw the scenario's noise."""
    rng = np.random.default_rng(scenario.seed)
    return perturb(chain, scenario.mismatch, rng), rng
