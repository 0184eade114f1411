"""Tests of arso.placement: repeated, complex, continuous and discrete poles on chains of 1-3 masses."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

import arso
from arso.discretize import c2d_hold
from arso.models import MassSpringChain
from arso.placement import match_poles, place_observer
from checks import assert_placed, raises_naming, simple_pole_tolerances
from strategies import FAST, QUICK, SAMPLE_TIMES, example_count, finite, physical_chains, stable_pole_sets

DT = 1e-3
REL = 1e-8  # our tolerance on placed (simple, well-conditioned) poles


def chain(n: int) -> MassSpringChain:
    return MassSpringChain(0.059, 6.43, [0.019] * n, [100.0] * n, [0.05] * n)


def pole_sets(n: int) -> dict[str, list[complex]]:
    return {
        "repeated": [-250.0] * n,
        "distinct": list(-np.linspace(100.0, 400.0, n)),
        "complex": [-150 + 120j, -150 - 120j] + [-300.0] * (n - 2),
        "complex-repeated": [-200 + 100j, -200 - 100j] * (n // 2) + [-250.0] * (n % 2),
    }


def check(A: np.ndarray, C: np.ndarray, L: np.ndarray, poles: list[complex], multiplicity: int) -> None:
    """Independent check: eig(A - L C) paired with the poles; cluster centroids to REL,
    simple poles to their conditioning (tests/checks.py)."""
    req = np.asarray(poles, dtype=complex)
    ach = match_poles(scipy.linalg.eigvals(A - L @ C), req)
    if multiplicity == 1:
        # Simple poles (distinct but close, e.g. 1.2 apart) are as accurate as their
        # condition numbers allow.
        assert np.all(np.abs(ach - req) / np.abs(req) <= simple_pole_tolerances(A - L @ C, ach))
        return
    for lam in np.unique(req):
        same = req == lam
        assert abs(np.mean(ach[same]) - lam) <= REL * abs(lam)
    # Each eigenvalue of a Jordan block of size m moves by ~(eps kappa)^(1/m); with the
    # balanced, scaled data kappa stays below ~1e4 here.
    bound = (1e-16 * 1e4) ** (1.0 / multiplicity) * 10.0
    assert np.max(np.abs(ach - req) / np.abs(req)) <= bound


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("view", ["plant", "encoder"])
@pytest.mark.parametrize("kind", ["repeated", "distinct", "complex", "complex-repeated"])
@pytest.mark.parametrize("domain", ["continuous", "discrete"])
def test_achieved_equals_requested(n: int, view: str, kind: str, domain: str) -> None:
    ch = chain(n)
    model = ch.plant_model() if view == "plant" else ch.full_model(outputs=("x_a",))
    poles = pole_sets(model.nstates)[kind]
    A = model.A
    if domain == "discrete":
        A = c2d_hold(model, DT, "zoh")[0]
        poles = list(np.exp(np.asarray(poles) * DT))
    res = place_observer(A, model.C, poles)
    mult = max(int(np.sum(np.isclose(poles, p, rtol=1e-12, atol=0))) for p in poles)
    check(A, model.C, res.gain, poles, mult)
    assert res.pole_error <= REL
    assert res.gain.shape == (model.nstates, 1)
    assert np.isfinite(res.cond_obsv) and res.cond_eigvec >= 1.0


@pytest.mark.parametrize("n", [1, 2, 3])
def test_distinct_poles_agree_with_scipy(n: int) -> None:
    model = chain(n).plant_model()
    poles = -np.linspace(100.0, 400.0, model.nstates)
    ours = place_observer(model.A, model.C, poles).gain
    theirs = scipy.signal.place_poles(model.A.T, model.C.T, poles).gain_matrix.T
    np.testing.assert_allclose(ours, theirs, rtol=1e-6)  # the single-output gain is unique


def test_scipy_refuses_what_we_place() -> None:
    model = chain(2).plant_model()
    with pytest.raises(ValueError):
        scipy.signal.place_poles(model.A.T, model.C.T, [-200.0] * 4)
    assert place_observer(model.A, model.C, [-200.0] * 4).pole_error <= REL


def test_unobservable_pair_names_the_mode() -> None:
    full = chain(2).full_model(outputs=("f_reac",))
    with pytest.raises(ValueError, match="rigid-body translation"):
        place_observer(full.A, full.C, [-100.0] * 6, state_names=full.state_names)


def test_input_errors() -> None:
    model = chain(1).plant_model()
    with pytest.raises(ValueError, match="poles must have 2"):
        place_observer(model.A, model.C, [-1.0])
    with pytest.raises(ValueError, match="conjugate"):
        place_observer(model.A, model.C, [-1.0 + 1j, -2.0])
    with pytest.raises(ValueError, match="single output row"):
        place_observer(model.A, np.eye(2), [-1.0, -2.0])


@settings(max_examples=example_count(40), deadline=None)
@given(st.integers(1, 3), st.data())
def test_random_chains_and_poles(n: int, data: st.DataObject) -> None:
    k = data.draw(st.lists(st.floats(30.0, 1000.0), min_size=n, max_size=n))
    c = data.draw(st.lists(st.floats(0.0, 0.3), min_size=n, max_size=n))
    ch = MassSpringChain(0.06, 6.0, [0.02] * n, k, c)
    model = ch.plant_model()
    base = data.draw(st.floats(50.0, 800.0))
    spread = data.draw(st.sampled_from([0.0, 0.2]))
    poles = list(-base * (1.0 + spread * np.arange(2 * n)))
    zp = list(np.exp(np.asarray(poles) * DT))
    phi = c2d_hold(model, DT, "foh")[0]
    res = place_observer(phi, model.C, zp)
    mult = 2 * n if spread == 0.0 else 1
    check(phi, model.C, res.gain, zp, mult)

# ---------------------------------------------------------------------------------------
# Properties over random valid and invalid input (hypothesis)


@FAST
@given(physical_chains(), SAMPLE_TIMES, st.booleans(), st.data())
def test_place_observer_places_random_stable_poles(chain: arso.MassSpringChain, dt: float, discrete: bool,
                                                   data: st.DataObject) -> None:
    model = chain.plant_model()
    _, poles = data.draw(stable_pole_sets(model.nstates))
    A = arso.c2d_hold(model, dt, "foh")[0] if discrete else model.A
    req = np.exp(np.asarray(poles) * dt) if discrete else np.asarray(poles)
    pl = arso.place_observer(A, model.C, req, domain="discrete" if discrete else "continuous")
    assert pl.gain.shape == (model.nstates, 1)
    assert_placed(pl, A - pl.gain @ model.C)
    np.testing.assert_allclose(np.sort_complex(pl.requested), np.sort_complex(req.astype(complex)), rtol=1e-15)


@QUICK
@given(physical_chains(), st.data())
def test_place_observer_rejects_invalid_pole_sets(chain: arso.MassSpringChain, data: st.DataObject) -> None:
    model = chain.plant_model()
    n = model.nstates
    good = [-200.0 - 10.0 * j for j in range(n)]
    what = data.draw(st.sampled_from(["count", "nan", "unstable-s", "unstable-z", "conjugate", "type"]))
    if what == "count":
        count = data.draw(st.sampled_from([n - 1, n + 1, 0]))
        raises_naming(ValueError, rf"poles must have {n} entries", lambda: arso.place_observer(model.A, model.C,
                                                                                             good[:1] * count))
    elif what == "nan":
        bad = list(good)
        bad[data.draw(st.integers(0, n - 1))] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        raises_naming(ValueError, "poles must be finite", lambda: arso.place_observer(model.A, model.C, bad))
    elif what == "unstable-s":
        bad = list(good)
        bad[data.draw(st.integers(0, n - 1))] = data.draw(finite(0.0, 1e3))
        raises_naming(ValueError, r"poles must be stable: got .* with Re >= 0",
                      lambda: arso.place_observer(model.A, model.C, bad, domain="continuous"))
    elif what == "unstable-z":
        phi = arso.c2d_hold(model, 1e-3)[0]
        bad = list(np.exp(np.asarray(good) * 1e-3))
        bad[data.draw(st.integers(0, n - 1))] = data.draw(st.sampled_from([1.0, -1.0, 1.5, -2.0]))
        raises_naming(ValueError, r"poles must be stable: got .* with \|z\| >= 1",
                      lambda: arso.place_observer(phi, model.C, bad, domain="discrete"))
    elif what == "conjugate":
        bad = list(good)
        bad[0] = complex(-100.0, data.draw(finite(1.0, 100.0)))
        raises_naming(ValueError, "conjugate", lambda: arso.place_observer(model.A, model.C, bad))
    else:
        raises_naming(TypeError, "poles must be", lambda: arso.place_observer(model.A, model.C, ["fast"] * n))


def test_discrete_poles_given_as_continuous_get_a_hint() -> None:
    # place_observer(domain="continuous") and the continuous paper form, which have no
    # pole_domain to point at, say how the two kinds relate.
    chain = arso.paper_chain()
    model = chain.plant_model()
    z_poles = [0.9, 0.85, 0.8, 0.75, 0.7, 0.65]
    hint = (r"with Re >= 0 \(continuous poles need Re < 0\); they lie inside the unit circle: continuous poles in "
            r"rad/s are s = ln\(z\)/Ts$")
    raises_naming(ValueError, hint, lambda: arso.place_observer(model.A, model.C, z_poles, domain="continuous"))
    raises_naming(ValueError, hint, lambda: arso.design_paper_form(chain, z_poles))
    raises_naming(ValueError, r"\(continuous poles need Re < 0\)$",  # one bad pole among good ones: no hint
                  lambda: arso.place_observer(model.A, model.C, [0.9, -1.0, -2.0, -3.0, -4.0, -5.0],
                                              domain="continuous"))


def test_continuous_poles_given_as_discrete_get_a_hint() -> None:
    model = arso.paper_chain().plant_model()
    phi = arso.c2d_hold(model, 1e-3)[0]
    s_poles = [-200.0 - 10.0 * j for j in range(model.nstates)]
    raises_naming(ValueError, r"with \|z\| >= 1 \(discrete poles must lie inside the unit circle\); they all have "
                              r"Re < 0, like continuous poles in rad/s: the discrete poles are z = exp\(p Ts\)$",
                  lambda: arso.place_observer(phi, model.C, s_poles, domain="discrete"))
    # One unstable z-pole among stable ones, or an unstable set not all in the left half
    # plane, is a plain error: no hint.
    z_poles = list(np.exp(np.asarray(s_poles) * 1e-3))
    for bad in ([-2.0] + z_poles[1:], [-300.0, 2.0] + z_poles[2:]):
        raises_naming(ValueError, r"inside the unit circle\)$",
                      lambda: arso.place_observer(phi, model.C, bad, domain="discrete"))


def test_unstable_poles_are_refused_with_their_facts() -> None:
    # A caller words its own remedy from the facts, not by editing the message.
    model = arso.paper_chain().plant_model()
    z_poles = [0.9, 0.85, 0.8, 0.75, 0.7, 0.65]
    with pytest.raises(arso.UnstablePolesError) as info:
        arso.place_observer(model.A, model.C, z_poles, domain="continuous")
    exc = info.value
    assert isinstance(exc, ValueError)
    assert exc.domain == "continuous" and exc.name == "poles" and exc.looks_misplaced
    np.testing.assert_array_equal(np.sort(exc.unstable.real), np.sort(z_poles))
    reworded = arso.UnstablePolesError(exc.poles, exc.domain, name="error poles", remedy="use rad/s")
    assert str(reworded) == ("error poles must be stable: got [0.65, 0.7, 0.75, 0.8, 0.85, 0.9] with Re >= 0 "
                             "(continuous poles need Re < 0); they lie inside the unit circle: use rad/s")
    # One unstable pole among stable ones: not misplaced, the remedy is not offered.
    mixed = arso.UnstablePolesError([0.5, -1.0], "continuous", remedy="use rad/s")
    assert not mixed.looks_misplaced and list(mixed.unstable) == [0.5]
    assert str(mixed) == "poles must be stable: got [0.5] with Re >= 0 (continuous poles need Re < 0)"
    discrete = arso.UnstablePolesError([-300.0, -320.0], "discrete", remedy="z = exp(p Ts)")
    assert discrete.looks_misplaced and str(discrete).endswith("like continuous poles in rad/s: z = exp(p Ts)")
    # It survives pickling (multiprocessing workers raise it) with its facts and message.
    import pickle

    back = pickle.loads(pickle.dumps(reworded))
    assert type(back) is arso.UnstablePolesError and str(back) == str(reworded) and back.remedy == "use rad/s"
    np.testing.assert_array_equal(back.poles, reworded.poles)


@QUICK
@given(physical_chains())
def test_place_observer_names_the_unobservable_mode(chain: arso.MassSpringChain) -> None:
    full = chain.full_model(outputs=("f_reac",))
    poles = [-300.0] * full.nstates
    if chain.ground_stiffness > 0.0:
        assert arso.place_observer(full.A, full.C, poles).pole_error <= REL
    else:
        raises_naming(ValueError, r"unobservable: the rigid-body translation",
                      lambda: arso.place_observer(full.A, full.C, poles, state_names=full.state_names))


# --- issue: a real pole with the real part of a complex pair -------------------------------

def test_real_pole_with_the_real_part_of_a_pair_is_placed() -> None:
    # (s + 2)(s^2 + 4 s + 5) = s^3 + 6 s^2 + 13 s + 10: for this chain of integrators the gain
    # is the characteristic polynomial's coefficients.
    placement = place_observer(np.eye(3, k=1), np.eye(1, 3), [-2 + 1j, -2 - 1j, -2])
    np.testing.assert_allclose(placement.gain.ravel(), [6.0, 13.0, 10.0], rtol=1e-13)
    assert placement.pole_error < 1e-12


def test_paired_poles_keep_conjugates_adjacent() -> None:
    from arso.placement import paired_poles

    poles = paired_poles([-2.0, -2 - 1j, -3, -2 + 1j, -2 + 5j, -2 - 5j], 6)
    for k, pole in enumerate(poles):
        if pole.imag > 0:
            assert poles[k + 1] == pole.conjugate()
    np.testing.assert_array_equal(poles, [-3, -2, -2 + 1j, -2 - 1j, -2 + 5j, -2 - 5j])


def test_a_wrong_gain_is_refused_not_returned(monkeypatch: pytest.MonkeyPatch) -> None:
    # Bring back the old ordering (the real pole between the conjugates): the Ackermann
    # loop then computes a wrong gain, which the conditioning check must refuse.
    import arso.placement as placement_module

    original = placement_module.paired_poles

    def interleaved(poles: object, n: int) -> np.ndarray:
        arr = original(poles, n)
        return arr[np.lexsort((arr.imag, arr.real))]

    monkeypatch.setattr(placement_module, "paired_poles", interleaved)
    with pytest.raises(ValueError, match=r"poles: the computed gain places .* more than the .* that the conditioning"):
        place_observer(np.eye(3, k=1), np.eye(1, 3), [-2 + 1j, -2 - 1j, -2])


def test_paper_form_with_shared_real_parts() -> None:
    chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03, 0.03, 0.03], stiffness=[700.0] * 3, damping=[0.5] * 3)
    poles = [-300, -300 + 200j, -300 - 200j, -500, -500 + 100j, -500 - 100j]
    design = arso.design_paper_form(chain, poles)
    requested = np.array(poles, dtype=complex)
    np.testing.assert_allclose(match_poles(design.achieved_poles, requested), requested, rtol=1e-8)


@pytest.mark.parametrize("argument", ["A", "C"])
def test_complex_matrices_are_a_type_error(argument: str) -> None:
    a, c = np.eye(2, k=1), np.eye(1, 2)
    args = {"A": a, "C": c}
    args[argument] = args[argument] * (1 + 1j)
    with pytest.raises(TypeError, match=rf"{argument} must be a real numeric array, got a complex array"):
        place_observer(args["A"], args["C"], [-1.0, -2.0])
