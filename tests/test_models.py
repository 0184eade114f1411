"""Tests of arso.models: LinearModel validation, as_model, MassSpringChain physics."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import arso
from arso.models import LinearModel, MassSpringChain, as_model
from checks import EPS, raises_naming
from strategies import QUICK, example_count, physical_chains

PAPER = dict(actuator_mass=0.059, force_constant=6.43, masses=[0.019] * 3, stiffness=[100.0] * 3, damping=[0.05] * 3)


def chains(max_masses: int = 3) -> st.SearchStrategy[MassSpringChain]:
    """Random physically plausible chains."""
    pos = st.floats(0.005, 0.5)
    return st.integers(1, max_masses).flatmap(lambda n: st.builds(
        MassSpringChain, pos, st.floats(1.0, 10.0), st.lists(pos, min_size=n, max_size=n),
        st.lists(st.floats(20.0, 2000.0), min_size=n, max_size=n),
        st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n),
        st.sampled_from([0.0, 50.0]), st.sampled_from([0.0, 0.1])))


class TestLinearModel:
    def test_shapes_and_readonly(self) -> None:
        m = LinearModel(np.eye(2), [[1.0], [0.0]], [[1.0, 0.0]], 0.0)
        assert (m.nstates, m.ninputs, m.noutputs) == (2, 1, 1)
        assert m.D.shape == (1, 1) and m.D[0, 0] == 0.0
        assert not m.isdiscrete
        with pytest.raises(ValueError):
            m.A[0, 0] = 3.0  # read-only copy

    @pytest.mark.parametrize("args, word", [
        ((np.ones((2, 3)), np.ones((2, 1)), np.ones((1, 2)), 0.0), "A must be square"),
        ((np.eye(2), np.ones((3, 1)), np.ones((1, 2)), 0.0), "B must have shape"),
        ((np.eye(2), np.ones((2, 1)), np.ones((1, 3)), 0.0), "C must have shape"),
        ((np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.ones((2, 2))), "D must have shape"),
    ])
    def test_bad_shapes_name_the_argument(self, args: tuple, word: str) -> None:
        with pytest.raises(ValueError, match=word):
            LinearModel(*args)

    def test_bad_dt_and_nonfinite(self) -> None:
        with pytest.raises(ValueError, match="dt"):
            LinearModel(np.eye(1), [[1.0]], [[1.0]], [[0.0]], dt=-1.0)
        with pytest.raises(ValueError, match="A must be finite"):
            LinearModel([[np.nan]], [[1.0]], [[1.0]], [[0.0]])
        with pytest.raises(ValueError, match="state_names"):
            LinearModel(np.eye(2), np.ones((2, 1)), np.ones((1, 2)), 0.0, state_names=("a",))

    def test_select(self) -> None:
        m = MassSpringChain(**PAPER).full_model(outputs=("x_a", "f_reac"))
        s = m.select(outputs=[1])
        assert s.output_names == ("f_reac",)
        np.testing.assert_array_equal(s.C, m.C[1:])
        with pytest.raises(ValueError, match="outputs"):
            m.select(outputs=[5])


class TestAsModel:
    def test_tuple_and_passthrough(self) -> None:
        m = as_model((np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))))
        assert isinstance(m, LinearModel) and m.dt is None
        assert as_model(m) is m
        assert as_model((np.eye(1), [[1.0]], [[1.0]], [[0.0]], 0.01)).dt == 0.01

    def test_python_control_statespace(self) -> None:
        import control

        sys = control.ss([[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
        m = as_model(sys)
        np.testing.assert_array_equal(m.A, sys.A)
        assert m.dt is None  # python-control's dt = 0 is continuous
        sysd = control.c2d(sys, 0.01)
        assert as_model(sysd).dt == pytest.approx(0.01)
        with pytest.raises(ValueError, match="unspecified"):
            as_model(control.ss(sys.A, sys.B, sys.C, sys.D, True))

    def test_scipy_statespace(self) -> None:
        import scipy.signal

        sys = scipy.signal.StateSpace([[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
        assert as_model(sys).dt is None

    def test_rejects_other_objects(self) -> None:
        with pytest.raises(TypeError, match="obj must be"):
            as_model(3.0)
        with pytest.raises(TypeError, match="obj as a tuple"):
            as_model((1, 2, 3))


class TestChain:
    @pytest.mark.parametrize("kwargs, word", [
        (dict(PAPER, actuator_mass=0.0), "actuator_mass"),
        (dict(PAPER, masses=[0.019, -1.0, 0.019]), "masses"),
        (dict(PAPER, stiffness=[100.0, 100.0]), "stiffness must have 3"),
        (dict(PAPER, damping=[0.1, -0.1, 0.1]), "damping"),
        (dict(PAPER, stiffness=[0.0, 100.0, 100.0]), "stiffness\\[0\\]"),
        (dict(PAPER, ground_stiffness=-1.0), "ground_stiffness"),
    ])
    def test_validation(self, kwargs: dict, word: str) -> None:
        with pytest.raises(ValueError, match=word):
            MassSpringChain(**kwargs)

    def test_full_model_is_newton(self) -> None:
        ch = MassSpringChain(0.05, 5.0, [0.02, 0.03], [100.0, 200.0], [0.1, 0.2], ground_stiffness=30.0,
                             ground_damping=0.05)
        full = ch.full_model(outputs=("x_a", "f_reac", "x2", "v1"))
        x = np.array([1e-3, 0.2, -2e-3, 0.1, 3e-3, -0.3])
        i = 0.7
        xd = full.A @ x + full.B[:, 0] * i
        f = 100.0 * (x[0] - x[2]) + 0.1 * (x[1] - x[3])
        f12 = 200.0 * (x[2] - x[4]) + 0.2 * (x[3] - x[5])
        fg = 30.0 * x[4] + 0.05 * x[5]
        np.testing.assert_allclose(xd, [x[1], (5.0 * i - f) / 0.05, x[3], (f - f12) / 0.02, x[5], (f12 - fg) / 0.03],
                                   rtol=1e-13)
        np.testing.assert_allclose(full.C @ x, [x[0], f, x[4], x[3]], rtol=1e-13)
        with pytest.raises(ValueError, match="unknown output"):
            ch.full_model(outputs=("x7",))

    def test_plant_model_matches_full(self) -> None:
        ch = MassSpringChain(**PAPER)
        full, plant = ch.full_model(outputs=("f_reac",)), ch.plant_model()
        np.testing.assert_array_equal(plant.A, full.A[2:, 2:])
        np.testing.assert_array_equal(plant.B, full.A[2:, :2])
        np.testing.assert_array_equal(plant.C, [[-100.0, -0.05, 0, 0, 0, 0]])
        np.testing.assert_array_equal(plant.D, [[100.0, 0.05]])
        np.testing.assert_array_equal(np.hstack([plant.D, plant.C]), full.C)
        assert plant.input_names == ("x_a", "v_a") and plant.output_names == ("f_reac",)

    def test_plant_first_order_is_a_permutation(self) -> None:
        ch = MassSpringChain(**PAPER)
        a, b = ch.full_model(), ch.full_model(order="plant-first")
        assert b.state_names[:2] == ("x1", "v1") and b.state_names[-2:] == ("x_a", "v_a")
        perm = [a.state_names.index(name) for name in b.state_names]
        np.testing.assert_array_equal(b.A, a.A[np.ix_(perm, perm)])
        np.testing.assert_array_equal(b.B, a.B[perm])
        np.testing.assert_array_equal(b.C, a.C[:, perm])

    def test_natural_frequencies_single_mass(self) -> None:
        ch = MassSpringChain(0.1, 1.0, [0.2], [50.0], [0.0])
        # Free 2-body: one rigid mode and sqrt(k (1/ma + 1/m1)).
        np.testing.assert_allclose(ch.natural_frequencies(), [0.0, np.sqrt(50.0 * (1 / 0.1 + 1 / 0.2))], atol=1e-6)
        np.testing.assert_allclose(ch.natural_frequencies("plant"), [np.sqrt(50.0 / 0.2)], rtol=1e-12)

    def test_natural_frequencies_of_a_free_chain_start_at_exactly_zero(self) -> None:
        # The docstring's "a zero for the rigid-body mode": eigh returned 1.1e-6 rad/s here.
        free = MassSpringChain(0.12, 8.0, [0.05, 0.04], [800.0, 500.0], [0.2, 0.1])
        assert free.natural_frequencies()[0] == 0.0 and free.natural_frequencies()[1] > 90.0
        grounded = MassSpringChain(0.12, 8.0, [0.05, 0.04], [800.0, 500.0], [0.2, 0.1], ground_stiffness=10.0)
        assert grounded.natural_frequencies()[0] > 1.0

    @settings(max_examples=example_count(30), deadline=None)
    @given(chains())
    def test_undamped_frequencies_are_eigenvalues(self, ch: MassSpringChain) -> None:
        undamped = MassSpringChain(ch.actuator_mass, ch.force_constant, ch.masses, ch.stiffness,
                                   [0.0] * ch.nmasses, ch.ground_stiffness, 0.0)
        w = np.sort(np.abs(np.imag(scipy.linalg.eigvals(undamped.plant_model().A))))[::2]
        np.testing.assert_allclose(w, undamped.natural_frequencies("plant"), rtol=1e-7)
        # Energy: the full A is  -M^-1 K, -M^-1 C  in the velocity rows.
        Mm, K, Cd = ch.mass_matrix(), ch.stiffness_matrix(), ch.damping_matrix()
        A = ch.full_model().A
        np.testing.assert_allclose(A[1::2, 0::2], -np.linalg.solve(Mm, K), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(A[1::2, 1::2], -np.linalg.solve(Mm, Cd), rtol=1e-12, atol=1e-12)
        assert np.allclose(K, K.T) and np.all(np.linalg.eigvalsh(K) >= -1e-9 * np.abs(K).max())

# ---------------------------------------------------------------------------------------
# Properties over random valid and invalid input (hypothesis)


@QUICK
@given(physical_chains(max_n=4))
def test_chain_models_have_the_right_shapes_and_are_finite(chain: arso.MassSpringChain) -> None:
    n = chain.nmasses
    full = chain.full_model()
    plant = chain.plant_model()
    assert (full.nstates, full.ninputs, full.noutputs) == (2 * n + 2, 1, 2)
    assert (plant.nstates, plant.ninputs, plant.noutputs) == (2 * n, 2, 1)
    for m in (full, plant):
        for mat in (m.A, m.B, m.C, m.D):
            assert np.all(np.isfinite(mat))
    k0, c0 = chain.stiffness[0], chain.damping[0]
    np.testing.assert_array_equal(plant.D, [[k0, c0]])
    np.testing.assert_array_equal(plant.C[0, :2], [-k0, -c0])
    assert chain.mass_matrix().shape == chain.stiffness_matrix().shape == (n + 1, n + 1)
    np.testing.assert_array_equal(chain.stiffness_matrix(), chain.stiffness_matrix().T)
    # A passive mechanical system: no pole in the open right half plane. The free chain's
    # rigid-body double zero is a 2x2 Jordan block, computed split by +-sqrt(eps ||A||).
    for m in (full, plant):
        p = m.poles()
        assert np.all(p.real <= 10.0 * np.sqrt(EPS * float(np.linalg.norm(m.A, 2))))
    w_full, w_plant = chain.natural_frequencies("full"), chain.natural_frequencies("plant")
    assert w_full.shape == (n + 1,) and w_plant.shape == (n,)
    assert np.all(np.isfinite(w_full)) and np.all(w_full >= 0.0) and np.all(np.diff(w_full) >= 0.0)
    if chain.ground_stiffness == 0.0:  # free end: the rigid-body mode has zero frequency
        assert w_full[0] <= 1e-6 * w_full[-1]


BAD_NUMBERS = st.sampled_from([0.0, -1.0, -1e-9, float("nan"), float("inf"), float("-inf")])


@QUICK
@given(physical_chains(), st.data())
def test_chain_rejects_invalid_parameters_naming_them(chain: arso.MassSpringChain, data: st.DataObject) -> None:
    kwargs: dict[str, Any] = dict(actuator_mass=chain.actuator_mass, force_constant=chain.force_constant,
                                  masses=list(chain.masses), stiffness=list(chain.stiffness),
                                  damping=list(chain.damping), ground_stiffness=chain.ground_stiffness,
                                  ground_damping=chain.ground_damping)
    n = chain.nmasses
    what = data.draw(st.sampled_from(["scalar", "entry", "length", "type", "empty"]))
    if what == "scalar":
        name = data.draw(st.sampled_from(["actuator_mass", "force_constant", "ground_stiffness", "ground_damping"]))
        bad = data.draw(BAD_NUMBERS)
        assume(not (name.startswith("ground") and bad == 0.0))  # a free end is valid
        kwargs[name] = bad
        raises_naming(ValueError, re.escape(name), lambda: arso.MassSpringChain(**kwargs))
    elif what == "entry":
        name = data.draw(st.sampled_from(["masses", "stiffness", "damping"]))
        i = data.draw(st.integers(0, n - 1))
        bad = data.draw(BAD_NUMBERS)
        # Zero is allowed for springs and dampers except the first spring.
        assume(not (bad == 0.0 and (name == "damping" or (name == "stiffness" and i > 0))))
        kwargs[name][i] = bad
        raises_naming(ValueError, re.escape(name), lambda: arso.MassSpringChain(**kwargs))
    elif what == "length":
        name = data.draw(st.sampled_from(["stiffness", "damping"]))
        size = data.draw(st.sampled_from([n - 1, n + 1]))
        assume(size >= 1)
        kwargs[name] = [1.0] * size
        raises_naming(ValueError, rf"{name} must have {n} entries", lambda: arso.MassSpringChain(**kwargs))
    elif what == "type":
        name = data.draw(st.sampled_from(["actuator_mass", "masses", "stiffness"]))
        kwargs[name] = "heavy" if name == "actuator_mass" else ["heavy"] * n
        raises_naming(TypeError, re.escape(name), lambda: arso.MassSpringChain(**kwargs))
    else:
        kwargs.update(masses=[], stiffness=[], damping=[])
        raises_naming(ValueError, "masses must have at least one entry", lambda: arso.MassSpringChain(**kwargs))


@pytest.mark.parametrize("argument", ["A", "B", "C", "D"])
def test_linear_model_refuses_complex_matrices(argument: str) -> None:
    matrices = {"A": -np.eye(2), "B": np.ones((2, 1)), "C": np.ones((1, 2)), "D": np.zeros((1, 1))}
    matrices[argument] = matrices[argument] * (1 + 1j)
    with pytest.raises(TypeError, match=rf"{argument} must be a real numeric array, got a complex array"):
        LinearModel(**matrices)


@pytest.mark.parametrize("field, value", [("actuator_mass", 0.059 + 1j), ("masses", [0.03 + 0.1j]),
                                          ("stiffness", [700.0j])])
def test_chain_refuses_complex_parameters(field: str, value: object) -> None:
    kwargs: dict[str, Any] = {"actuator_mass": 0.059, "force_constant": 6.43, "masses": [0.03], "stiffness": [700.0],
                              "damping": [0.5]}
    kwargs[field] = value
    with pytest.raises(TypeError, match=rf"{field} must be a"):
        MassSpringChain(**kwargs)
