"""python-control and scipy interoperability: LinearModel.to_control/to_scipy, as_model of transfer functions."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal

from arso.models import LinearModel, MassSpringChain, as_model

CHAIN = MassSpringChain(0.059, 6.43, [0.019] * 2, [300.0, 250.0], [0.1, 0.08])


def test_to_control_keeps_matrices_names_and_time_base() -> None:
    model = CHAIN.full_model()
    sys = model.to_control()
    assert isinstance(sys, control.StateSpace)
    np.testing.assert_array_equal(sys.A, model.A)
    np.testing.assert_array_equal(sys.B, model.B)
    assert sys.dt == 0 and sys.isctime()
    assert sys.state_labels == list(model.state_names)
    discrete = LinearModel(np.eye(2) * 0.5, [[1.0], [0.0]], [[1.0, 1.0]], 0.0, dt=1e-3)
    assert discrete.to_control().dt == 1e-3


def test_to_control_response_equals_dlsim_of_to_scipy() -> None:
    model = LinearModel([[0.9, 0.1], [0.0, 0.8]], [[0.0], [1.0]], [[1.0, 0.0]], 0.0, dt=1e-3)
    u = np.sin(np.arange(50) * 0.3)
    ctl = control.forced_response(model.to_control(), np.arange(50) * 1e-3, u).outputs
    _, sp, _ = scipy.signal.dlsim(model.to_scipy(), u)
    np.testing.assert_allclose(ctl, sp.ravel(), rtol=1e-12, atol=1e-15)
    # By hand: y[k] = x1[k], x[k+1] = A x[k] + B u[k].
    x = np.zeros(2)
    want = []
    for uk in u:
        want.append(x[0])
        x = model.A @ x + model.B[:, 0] * uk
    np.testing.assert_allclose(sp.ravel(), want, rtol=1e-12, atol=1e-15)


def test_to_scipy_time_base() -> None:
    assert CHAIN.full_model().to_scipy().dt is None
    assert isinstance(LinearModel([[0.5]], [[1.0]], [[1.0]], 0.0, dt=0.1).to_scipy(), scipy.signal.dlti)


def test_round_trip_through_both_libraries() -> None:
    model = CHAIN.plant_model()
    for converted in (model.to_control(), model.to_scipy()):
        back = as_model(converted)
        np.testing.assert_array_equal(back.A, model.A)
        np.testing.assert_array_equal(back.D, model.D)
        assert back.dt is None


@pytest.mark.parametrize("make", [
    lambda: control.tf([2.0], [1.0, 3.0, 2.0]),
    lambda: scipy.signal.TransferFunction([2.0], [1.0, 3.0, 2.0]),
    lambda: scipy.signal.ZerosPolesGain([], [-1.0, -2.0], 2.0),
], ids=["control.tf", "scipy.TransferFunction", "scipy.ZerosPolesGain"])
def test_as_model_of_continuous_transfer_functions(make) -> None:
    model = as_model(make())
    assert model.dt is None and model.nstates == 2
    np.testing.assert_allclose(np.sort(model.poles().real), [-2.0, -1.0], rtol=1e-12)
    # 2 / ((s + 1)(s + 2)) has DC gain 1.
    dc = (model.D - model.C @ np.linalg.solve(model.A, model.B))[0, 0]
    assert dc == pytest.approx(1.0, rel=1e-12)


def test_as_model_of_discrete_transfer_functions_keeps_dt() -> None:
    for tf in (control.tf([0.5], [1.0, -0.5], 0.01), scipy.signal.TransferFunction([0.5], [1.0, -0.5], dt=0.01)):
        model = as_model(tf)
        assert model.dt == 0.01
        np.testing.assert_allclose(model.poles(), [0.5])
    assert as_model(control.tf([1.0], [1.0, 1.0]), dt=0.1).dt == 0.1


def test_kalman_gain_g_and_n_match_python_control_dlqe() -> None:
    from arso.kalman_design import kalman_gain

    A = np.array([[1.0, 1e-3, 0.0], [-0.3, 0.98, 0.01], [0.0, 0.0, 0.95]])
    G = np.array([[0.0, 0.0], [1.0, 0.0], [0.2, 1.0]])
    C = np.array([[1.0, 0.0, 0.0]])
    QN = np.array([[2e-3, 1e-4], [1e-4, 1e-3]])
    RN = np.array([[1e-4]])
    NN = np.array([[2e-6], [-1e-6]])
    L, P_ctl, _ = control.dlqe(A, G, C, QN, RN)  # python-control 0.10 has no cross covariance
    k_pred, _, P = kalman_gain(A, C, QN, RN, G=G)
    np.testing.assert_allclose(k_pred, L, rtol=1e-9)
    np.testing.assert_allclose(P, P_ctl, rtol=1e-9)
    # With N: the Riccati recursion of the correlated-noise predictor, iterated to convergence.
    k_pred, k_c, P = kalman_gain(A, C, QN, RN, G=G, N=NN)
    Pi, Qw, S = np.zeros((3, 3)), G @ QN @ G.T, G @ NN
    for _ in range(20000):
        gain = (A @ Pi @ C.T + S) @ np.linalg.inv(C @ Pi @ C.T + RN)
        Pi = A @ Pi @ A.T + Qw - gain @ (A @ Pi @ C.T + S).T
    np.testing.assert_allclose(P, Pi, rtol=1e-8)
    np.testing.assert_allclose(k_pred, gain, rtol=1e-8)
    np.testing.assert_allclose(k_c, P @ C.T @ np.linalg.inv(C @ P @ C.T + RN), rtol=1e-12)
    assert not np.allclose(k_pred, A @ k_c, rtol=1e-6)  # N matters
    # Without N and with G = I this is the plain call.
    plain = kalman_gain(A, C, G @ QN @ G.T, RN)
    np.testing.assert_allclose(kalman_gain(A, C, QN, RN, G=G)[0], plain[0], rtol=1e-12)
    with pytest.raises(ValueError, match=r"Q must have shape \(2, 2\) to match G"):
        kalman_gain(A, C, np.eye(3), RN, G=G)
    with pytest.raises(ValueError, match=r"N must have shape \(2, 1\)"):
        kalman_gain(A, C, QN, RN, G=G, N=np.zeros((3, 1)))


def test_place_is_the_observer_counterpart_of_python_control_place() -> None:
    # arso.place's docstring: equal to control.place(A.T, C.T, p).T where both succeed.
    import arso

    model = MassSpringChain(0.059, 6.43, [0.019] * 2, [300.0, 250.0], [0.1, 0.08]).plant_model()
    poles = [-60.0 + 40.0j, -60.0 - 40.0j, -90.0, -120.0]
    ours = arso.place(model.A, model.C, poles)
    theirs = control.place(model.A.T, model.C.T, poles).T
    np.testing.assert_allclose(ours, theirs, rtol=1e-8)
    assert ours.shape == (4, 1)
