"""The exact Jacobian of identify's prediction-error stage against central differences.

The stage's errors are differentiated step by step (matrix exponential, Riccati solution,
the predictor's run); here each column is compared with a central difference of the errors
themselves, at a start 20 % off, on a chain with every kind of parameter (masses, springs,
dampers, a spring and a damper to the ground). Step 1e-4 in the log-parameter: its
truncation error is about 1e-8 of the column, its rounding error smaller. Tolerance, fixed
before measuring: 1e-6 of each column's largest entry (a dropped term of the derivative,
such as the gain's dependence on the parameters, is of the order of the column itself).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import scipy.linalg

from arso._model_derivatives import _expm_frechet_directions
from arso._prediction_error import _error_derivatives, _predictor
from arso.identify import _eliminated, chain_parameters, with_parameters
from arso.models import MassSpringChain
from arso.reaction_forces import integrator_exponent
from arso.simulate import Scenario, chirp, simulate_plant

DT = 1e-3
TRUE = MassSpringChain(0.059, 6.43, [0.019, 0.025], [300.0, 250.0], [0.10, 0.08], ground_stiffness=40.0,
                       ground_damping=0.05)
NAMES = ("m1", "m2", "k0", "k1", "c0", "c1", "k_g", "c_g")
STEP = 1e-4
TOLERANCE = 1e-6
GAIN, BANDWIDTH, SKIP = 1.0, 628.0, 1


@pytest.fixture(scope="module")
def record() -> tuple[np.ndarray, np.ndarray]:
    sc = Scenario(reference=chirp(0.002, 0.5, 60.0, 1.0), duration=1.0, current_noise=0.02, seed=7)
    rec = simulate_plant(TRUE, sc)
    return rec.x_encoder, rec.i_command


def start() -> MassSpringChain:
    p = chain_parameters(TRUE)
    return with_parameters(TRUE, {n: p[n] * (1.0 + 0.2 * (-1) ** j) for j, n in enumerate(NAMES)})


def errors(chain: MassSpringChain, record: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    return _predictor(chain, *record, DT, GAIN, BANDWIDTH).e[SKIP:]


def shifted(chain: MassSpringChain, name: str, step: float) -> MassSpringChain:
    return with_parameters(chain, {name: chain_parameters(chain)[name] * np.exp(step)})


def central(function, chain: MassSpringChain, name: str) -> np.ndarray:
    return (function(shifted(chain, name, STEP)) - function(shifted(chain, name, -STEP))) / (2.0 * STEP)


def assert_columns_close(exact: np.ndarray, numeric: np.ndarray) -> None:
    scale = np.max(np.abs(numeric), axis=0)
    assert np.all(scale > 0.0)
    assert np.all(np.max(np.abs(exact - numeric), axis=0) <= TOLERANCE * scale)


def test_error_derivatives_match_central_differences(record):
    chain = start()
    exact = _error_derivatives(_predictor(chain, *record, DT, GAIN, BANDWIDTH), NAMES, SKIP)
    assert exact.shape == (record[0].size - 2 - SKIP, 3, len(NAMES))
    for j, name in enumerate(NAMES):
        assert_columns_close(exact[:, :, j], central(lambda c: errors(c, record), chain, name))


@pytest.mark.parametrize("actuator", [["m_a"], ["k_f"], []])
def test_eliminated_actuator_parameter_moves_with_the_plant(record, actuator):
    chain = start()
    m, kf = 0.9 * TRUE.actuator_mass, 1.1 * TRUE.force_constant
    run = _predictor(chain, *record, DT, GAIN, BANDWIDTH)
    derivatives = functools.partial(_error_derivatives, run, NAMES, SKIP)
    _, m_fit, kf_fit, J = _eliminated(run.e[SKIP:], derivatives, actuator, m, kf)
    # the solved parameter is not the one passed in, so its dependence on the plant counts
    assert (m_fit != m) == (actuator == ["m_a"]) and (kf_fit != kf) == (actuator == ["k_f"])
    for j, name in enumerate(NAMES):
        numeric = central(lambda c: _eliminated(errors(c, record), None, actuator, m, kf)[0], chain, name)
        assert_columns_close(J[:, j:j + 1], numeric[:, None])


@pytest.mark.parametrize("scale", [1e-3, 1.0, 30.0])
def test_frechet_derivatives_in_several_directions_match_scipy(scale):
    # small and large norms: no squaring, and several squarings
    A = scale * integrator_exponent(TRUE, DT)
    E = np.random.default_rng(3).standard_normal((4, *A.shape))
    batch = _expm_frechet_directions(A, E)
    for k in range(E.shape[0]):
        one = scipy.linalg.expm_frechet(A, E[k], compute_expm=False)
        assert np.max(np.abs(batch[k] - one)) <= 1e-12 * np.max(np.abs(one))
