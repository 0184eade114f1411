"""Tests of arso.observability: the chain's observability facts (docs/design.md, "Models"), and the PBH test."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arso
from arso.discretize import c2d
from arso.models import LinearModel, MassSpringChain
from arso.observability import obsv, observability
from strategies import QUICK, example_count, physical_chains

PAPER = MassSpringChain(0.059, 6.43, [0.019] * 3, [100.0] * 3, [0.05] * 3)


def test_obsv_matches_powers() -> None:
    A = np.array([[0.0, 1.0], [-3.0, -0.5]])
    C = np.array([[2.0, 1.0]])
    np.testing.assert_array_equal(obsv(A, C), np.vstack([C, C @ A]))
    with pytest.raises(ValueError, match="C must have 2 columns"):
        obsv(A, np.ones((1, 3)))


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("damping", [0.0, 0.05])
def test_free_full_chain_rigid_body_invisible_to_reaction_force(n: int, damping: float) -> None:
    ch = MassSpringChain(0.059, 6.43, [0.019] * n, [100.0] * n, [damping] * n)
    rep = observability(ch.full_model(outputs=("f_reac",)))
    assert not rep.is_observable
    assert rep.rank == 2 * n  # rigid-body position and velocity: a 2-dimensional unobservable subspace
    assert len(rep.unobservable) == 1
    mode = rep.unobservable[0]
    assert mode.name == "rigid-body translation"
    assert abs(mode.eigenvalue) < 1e-9
    shape = np.real(mode.shape)
    np.testing.assert_allclose(shape[0::2], shape[0], rtol=1e-9)  # all positions equal
    np.testing.assert_allclose(shape[1::2], 0.0, atol=1e-9)  # at rest
    assert "rigid-body translation" in rep.summary()


@pytest.mark.parametrize("n", [1, 2, 3])
def test_plant_side_and_encoder_views_are_observable(n: int) -> None:
    ch = MassSpringChain(0.059, 6.43, [0.019] * n, [100.0] * n, [0.05] * n)
    for model in (ch.plant_model(), ch.full_model(outputs=("x_a",)),
                  MassSpringChain(0.059, 6.43, [0.019] * n, [100.0] * n, [0.05] * n, 50.0).full_model(
                      outputs=("f_reac",))):
        rep = observability(model)
        assert rep.is_observable and rep.rank == model.nstates and rep.unobservable == ()


def test_conditioning_of_three_mass_chain() -> None:
    # docs/design.md ("Models") quotes this chain: with k = 100 N/m, c = 0.05 N s/m
    # (the paper gives no springs) the raw plant-side matrix has cond 4.1e10 and the full
    # system seen by the encoder 1.9e13; scaling time and units brings both to single
    # digits, so the ill-conditioning is one of units, not of the physics.
    plant = observability(PAPER.plant_model())
    assert 1e10 < plant.cond < 1e11
    assert plant.cond_scaled < 10.0
    enc = observability(PAPER.full_model(outputs=("x_a",)))
    assert 1e12 < enc.cond < 1e14
    assert enc.cond_scaled < 10.0


def test_discrete_model_same_verdict() -> None:
    rep = observability(c2d(PAPER.full_model(outputs=("f_reac",)), 1e-3))
    assert not rep.is_observable
    assert rep.unobservable[0].name == "rigid-body translation"
    assert abs(rep.unobservable[0].eigenvalue - 1.0) < 1e-9
    assert observability(c2d(PAPER.plant_model(), 1e-3)).is_observable


def test_pbh_names_an_oscillatory_mode() -> None:
    # Two identical decoupled oscillators, output the difference: the common mode is hidden.
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1, 0] = A[3, 2] = -100.0
    A[1, 1] = A[3, 3] = -1.0
    C = np.array([[1.0, 0.0, -1.0, 0.0]])
    # Repeated eigenvalues: no single-output pair can be observable; PBH says which mode.
    rep = observability(LinearModel(A, np.zeros((4, 1)), C, 0.0, state_names=("x1", "v1", "x2", "v2")))
    assert not rep.is_observable
    names = {m.name for m in rep.unobservable}
    assert all(name.startswith("oscillatory mode (wn 10") for name in names)
    for m in rep.unobservable:
        assert abs(C @ m.shape) < 1e-12 and np.allclose(A @ m.shape, m.eigenvalue * m.shape)


def test_a_disconnected_mass_is_named() -> None:
    # No spring to mass 2: it can sit anywhere, unseen; the mode says which mass, where
    # "static mode" alone left the user to find it.
    chain = MassSpringChain(0.059, 6.43, [0.019, 0.019], [300.0, 0.0], [0.1, 0.0])
    rep = observability(chain.plant_model())
    assert [m.name for m in rep.unobservable] == ["static mode moving x2 only"]
    with pytest.raises(ValueError, match=r"^system: the design model \(Phi, C\) is unobservable: the static mode "
                                         r"moving x2 only \(eigenvalue z = 1\+0j"):
        arso.design_arso(chain, [-50.0, -60.0, -70.0, -80.0], 1e-3)
    for design in (arso.kalman_reaction, arso.kalman_encoder):
        with pytest.raises(ValueError, match=r"^system: the design model \(Phi, C\) is not detectable: the static "
                                             r"mode moving x2 only, eigenvalue z = 1\+0j"):
            design(chain, 1e-3)


def test_an_unnamed_static_mode_reads_as_one_phrase() -> None:
    # A double integrator seen through its velocity: without state names the hidden mode
    # at s = 0 cannot be called rigid-body; its name and eigenvalue read once each.
    rep = observability(([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[0.0, 1.0]], [[0.0]]))
    assert [m.name for m in rep.unobservable] == ["static mode"]
    assert rep.summary().endswith("; unobservable: static mode (eigenvalue 0+0j)")
    with pytest.raises(ValueError, match=r"^\(A, C\) is unobservable: the static mode \(eigenvalue 0\+0j\) is "
                                         r"invisible to the output, so no gain can move it$"):
        arso.place([[0.0, 1.0], [0.0, 0.0]], [[0.0, 1.0]], [-1.0, -2.0])


def test_bad_tol() -> None:
    with pytest.raises(ValueError, match="tol"):
        observability(PAPER.plant_model(), tol=2.0)


@settings(max_examples=example_count(40), deadline=None)
@given(st.integers(1, 3), st.data())
def test_random_chains(n: int, data: st.DataObject) -> None:
    k = data.draw(st.lists(st.floats(20.0, 2000.0), min_size=n, max_size=n))
    c = data.draw(st.lists(st.floats(0.0, 0.5), min_size=n, max_size=n))
    m = data.draw(st.lists(st.floats(0.005, 0.2), min_size=n, max_size=n))
    ch = MassSpringChain(0.06, 6.0, m, k, c)
    assert observability(ch.plant_model()).is_observable
    rep = observability(ch.full_model(outputs=("f_reac",)))
    assert [u.name for u in rep.unobservable] == ["rigid-body translation"]

# ---------------------------------------------------------------------------------------
# Properties over random valid and invalid input (hypothesis)


@QUICK
@given(physical_chains(max_n=4))
def test_observability_of_random_chains(chain: arso.MassSpringChain) -> None:
    n = chain.nmasses
    plant = arso.observability(chain.plant_model())
    assert plant.is_observable and plant.rank == 2 * n and not plant.unobservable
    full = arso.observability(chain.full_model(outputs=("f_reac",)))
    if chain.ground_stiffness > 0.0:
        assert full.is_observable, full.summary()
    else:
        # Free end: the uniform translation does not stretch the first spring.
        assert not full.is_observable
        assert [m.name for m in full.unobservable] == ["rigid-body translation"]
        mode = full.unobservable[0]
        assert abs(mode.eigenvalue) <= 1e-6 * float(np.max(np.abs(chain.full_model().poles())))
        positions = np.abs(mode.shape[0::2])
        np.testing.assert_allclose(positions, positions[0], rtol=1e-6)
        np.testing.assert_allclose(np.abs(mode.shape[1::2]), 0.0, atol=1e-6)
        # The unobservable subspace: position and velocity of the translation, unless the
        # ground damper makes the uniform velocity decay (then only the position).
        expected_rank = 2 * n + 2 - (1 if chain.ground_damping > 0.0 else 2)
        assert full.rank == expected_rank, full.summary()


def test_rank_of_a_slow_mode_beside_fast_ones() -> None:
    # A ground damper slows the uniform velocity to -0.37 rad/s while the first spring rings
    # at ~200 rad/s. A has ten distinct eigenvalues here, so the rank is the number of
    # eigenvectors v with C v != 0: all but the translation's (numpy's eig: the smallest
    # other |C v| is 8e-7 of |C|, the translation's 3e-16), i.e. 9 of 10. The rank of
    # obsv(A, C) loses the slow mode below the rounding of the fast ones' tenth powers (it
    # read 8; a hypothesis example of test_observability_of_random_chains found it).
    chain = MassSpringChain(0.0234375, 1.0, [0.0625] * 4, [1172.0, 50.0, 50.0, 50.0], [0.0] * 4, 0.0, 0.1)
    for model in (chain.full_model(outputs=("f_reac",)), c2d(chain.full_model(outputs=("f_reac",)), 1e-3)):
        rep = observability(model)
        assert [m.name for m in rep.unobservable] == ["rigid-body translation"]
        assert rep.rank == 9, rep.summary()


def test_readme_scaled_condition_number_is_the_measured_one() -> None:
    # Recomputed in plain NumPy (time by the spectral radius of A, output row and columns to unit norm).
    import pathlib
    import re

    m = arso.paper_chain().plant_model()
    A, C = np.asarray(m.A), np.asarray(m.C)
    a = A / np.max(np.abs(np.linalg.eigvals(A)))
    rows = [C / np.linalg.norm(C)]
    for _ in range(A.shape[0] - 1):
        rows.append(rows[-1] @ a)
    o = np.vstack(rows)
    measured = np.linalg.cond(o / np.linalg.norm(o, axis=0))
    readme = (pathlib.Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    stated = re.search(r"scaled, the condition number is ([0-9]+(?:\.[0-9]+)?)", readme)
    assert stated is not None
    assert stated.group(1) == f"{measured:.2g}", measured
