"""A continuous state matrix given to a discrete design (kalman_gain, dlqe, place_observer) warns; no false alarms."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest
import scipy.linalg
from hypothesis import example, given
from hypothesis import strategies as st

import arso
from arso.discretize import c2d_hold
from arso.lag import lag_model
from peers import peer_cases
from strategies import FAST, SAMPLE_TIMES, physical_chains

W = arso.ContinuousMatrixWarning


@contextmanager
def warning_is_error() -> Iterator[None]:
    with warnings.catch_warnings():
        warnings.simplefilter("error", W)
        yield


def discrete_calls(a: np.ndarray, c: np.ndarray) -> dict[str, Callable[[], Any]]:
    """The three discrete designs on ``(a, c)``, with noise and poles that fit any ``n``."""
    n = a.shape[0]
    z_poles = np.linspace(0.5, 0.6, n)
    return {
        "kalman_gain": lambda: arso.kalman_gain(a, c, 1e-6 * np.eye(n), 1e-6 * np.eye(c.shape[0])),
        "dlqe": lambda: arso.dlqe(a, np.eye(n), c, 1e-6 * np.eye(n), 1e-6 * np.eye(c.shape[0])),
        "place_observer": lambda: arso.place_observer(a, c, z_poles, domain="discrete"),
    }


REMEDY = {"kalman_gain": r"if phi is continuous, discretise it first \(phi = scipy.linalg.expm\(phi \* Ts\)",
          "dlqe": r"if A is continuous, discretise it first .*; or design the continuous filter with arso.lqe$",
          "place_observer": r"if A is continuous, pass domain='continuous' with poles in rad/s, or discretise"}


@FAST
@given(physical_chains(), st.sampled_from(["plant", "full"]))
def test_a_continuous_chain_given_to_a_discrete_design_warns(chain: arso.MassSpringChain, view: str) -> None:
    model = chain.plant_model() if view == "plant" else chain.full_model(outputs=("x_a",))
    rho = float(np.max(np.abs(np.linalg.eigvals(model.A))))
    assert rho > 20.0  # 10-100 g on 50-2000 N/m: every chain has a mode above 20 rad/s
    for name, call in discrete_calls(model.A, model.C).items():
        with warning_is_error(), pytest.raises(W, match=rf"has spectral radius [0-9.e+]+: .*{REMEDY[name]}"):
            call()


def test_a_slow_continuous_chain_was_accepted_silently() -> None:
    # A 20 rad/s oscillator as phi: the Riccati equation solves, and the gain is meaningless.
    a, c = np.array([[0.0, 1.0], [-400.0, -1.0]]), np.array([[1.0, 0.0]])
    for name, call in discrete_calls(a, c).items():
        with pytest.warns(W, match=r"spectral radius 20: .* a plant growing 20-fold per sample, as a continuous "
                                   r"state matrix a mode of 20 rad/s") as record:
            call()
        # Attributed to the caller's line, not to arso's internals.
        assert [w.filename for w in record if w.category is W] == [__file__], name


@FAST
@given(physical_chains(), SAMPLE_TIMES, st.sampled_from(["zoh", "foh"]))
# A light third mass on a stiff spring, barely seen at x_a (|C v| = 2e-8): at Ts = 1e-4 s the
# discrete PBH test, scaled by ||Phi|| ~ 1 rather than ||Phi - I|| and balanced on Phi rather
# than Phi - I, called it unobservable (place_observer and kalman_gain refused the full model);
# at 2.5e-4 s it was observable.
@example(chain=arso.MassSpringChain(0.19999999999999998, 1.0, (0.0625, 0.0625, 0.015625), (50.0, 50.0, 957.0),
                                    (0.0, 0.0, 0.5), ground_stiffness=100.0, ground_damping=0.0),
         dt=1e-4, hold="zoh")
@example(chain=arso.MassSpringChain(0.19999999999999998, 1.0, (0.0625, 0.0625, 0.015625), (50.0, 50.0, 1050.0),
                                    (0.0, 0.0, 0.0), ground_stiffness=100.0, ground_damping=0.0),
         dt=1e-4, hold="zoh")
def test_discretised_chains_never_warn(chain: arso.MassSpringChain, dt: float, hold: str) -> None:
    plant = chain.plant_model()
    full = chain.full_model(outputs=("x_a",))
    with warning_is_error():
        for model in (plant, full):
            phi = c2d_hold(model, dt, hold)[0]  # type: ignore[arg-type]
            # A passive chain: on or inside the circle (the rigid body's double 1 is computed to sqrt(eps)).
            assert np.max(np.abs(np.linalg.eigvals(phi))) <= 1.0 + 1e-6
            for call in discrete_calls(phi, model.C).values():
                call()
        lag = lag_model(chain, dt, hold)  # type: ignore[arg-type]
        for call in discrete_calls(lag.phi, lag.c).values():
            call()
        # The designs built on these models, end to end.
        arso.kalman_reaction(chain, dt, hold=hold)  # type: ignore[arg-type]
        arso.kalman_reaction(chain, dt, hold=hold, lag=True)  # type: ignore[arg-type]
        arso.kalman_encoder(chain, dt, disturbance=True)
        arso.design_arso(chain, [-300.0 - 10.0 * j for j in range(plant.nstates)], dt, hold=hold)  # type: ignore[arg-type]


def test_python_control_style_calls_do_not_warn() -> None:
    # Scalars and unstable discrete plants of modest growth, as python-control users write them.
    with warning_is_error():
        for a in (0.0, 0.5, 2.0, -9.9, [[1.0, 0.1], [0.0, 1.0]], [[0.0, 1.0], [0.0, 0.0]]):
            n = np.atleast_2d(a).shape[0]
            arso.dlqe(a, np.eye(n), np.eye(1, n), np.eye(n), 1.0)
            arso.kalman_gain(np.atleast_2d(a), np.eye(1, n), np.eye(n), [[1.0]])
        # scipy's DARE benchmarks (spectral radii 0 to 3, nilpotent ones among them), solved or refused.
        for case in peer_cases("riccati_cases", "DARE"):
            a = np.asarray(case["a"])
            if np.iscomplexobj(a):
                continue
            assert np.max(np.abs(np.linalg.eigvals(a))) <= 10.0
            try:
                arso.kalman_gain(a.T, np.asarray(case["b"]).T, case["q"], case["r"])
            except (ValueError, TypeError):
                pass


def test_lqe_takes_a_continuous_matrix_of_any_radius() -> None:
    # No test can tell a discrete phi given to lqe: a continuous A may have any eigenvalues,
    # and a stiff chain's are in the hundreds of rad/s. lqe must not borrow the discrete check.
    model = arso.paper_chain().full_model(outputs=("x_a",))
    n = model.nstates
    assert np.max(np.abs(np.linalg.eigvals(model.A))) > 100.0
    with warning_is_error():
        L, _, poles = arso.lqe(model.A, np.eye(n), model.C, 1e-6 * np.eye(n), [[1e-12]])
    assert np.all(poles.real < 0.0)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(scipy.linalg.eigvals(model.A - L @ model.C)))
