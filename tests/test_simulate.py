"""The sampled-data simulator and the metrics, against independent computations."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from arso.models import MassSpringChain
from arso.simulate import PositionLoop, Scenario, chirp, metrics, multisine, perturb, simulate_plant, steps

CHAIN = MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0, 250.0, 350.0], [0.1, 0.08, 0.12])


def test_exact_discretisation_matches_an_ode_solver_on_the_sampled_loop() -> None:
    """Re-run the same loop with solve_ivp between samples (tight tolerances) and compare."""
    scenario = Scenario(duration=0.2, encoder_resolution=0.0)
    rec = simulate_plant(CHAIN, scenario)
    a, b = CHAIN.full_model().A, CHAIN.full_model().B[:, 0]
    x = np.zeros(8)
    for k in range(len(rec.t) - 1):
        np.testing.assert_allclose(x, rec.x_true[k], rtol=0, atol=1e-9 * (1 + np.abs(rec.x_true).max()))
        sol = scipy.integrate.solve_ivp(lambda _t, s: a @ s + b * rec.i_applied[k], (0, 1e-3), x, rtol=1e-12, atol=1e-15, method="DOP853")
        x = sol.y[:, -1]


def test_rk4_path_equals_exact_path_when_friction_vanishes() -> None:
    exact = simulate_plant(CHAIN, Scenario(duration=0.5))
    rk4 = simulate_plant(CHAIN, Scenario(duration=0.5, coulomb_friction=1e-12))
    assert np.max(np.abs(rk4.x_true - exact.x_true)) < 1e-8 * np.max(np.abs(exact.x_true))


def test_viscous_friction_alone_is_exact() -> None:
    """Viscous friction is linear: the exact path on the plant with it in the actuator's row."""
    rec = simulate_plant(CHAIN, Scenario(duration=0.3, viscous_friction=2.0))
    a, b = CHAIN.full_model().A.copy(), CHAIN.full_model().B[:, 0]
    a[1, 1] -= 2.0 / 0.059
    block = np.zeros((9, 9))  # the plant has a free rigid-body mode: a is singular
    block[:8, :8], block[:8, 8] = a * 1e-3, b * 1e-3
    phi, gamma = scipy.linalg.expm(block)[:8, :8], scipy.linalg.expm(block)[:8, 8]
    for k in range(len(rec.t) - 1):
        np.testing.assert_allclose(rec.x_true[k + 1], phi @ rec.x_true[k] + gamma * rec.i_applied[k], rtol=0,
                                   atol=1e-12 * np.abs(rec.x_true).max())


def _plain_rk4(a: np.ndarray, b: np.ndarray, x: np.ndarray, current: float, coulomb: float, h: float, steps: int) -> np.ndarray:
    def rhs(s: np.ndarray) -> np.ndarray:
        ds = a @ s + b * current
        ds[1] -= coulomb * math.tanh(s[1] / 1e-3) / 0.059
        return ds

    for _ in range(steps):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * h * k1)
        k3 = rhs(x + 0.5 * h * k2)
        k4 = rhs(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_coulomb_path_is_plain_rk4() -> None:
    """Each sample of the Coulomb path is 20 textbook RK4 steps of the friction ODE, to rounding,
    both while the actuator moves fast one way (friction saturated) and through reversals."""
    scenario = Scenario(duration=0.6, encoder_resolution=0.0, viscous_friction=0.5, coulomb_friction=0.05)
    rec = simulate_plant(CHAIN, scenario)
    v = rec.x_true[:, 1]
    assert np.mean(np.abs(v) > 0.05) > 0.3 and np.any(np.diff(np.sign(v)) != 0)  # both regimes occur
    a, b = CHAIN.full_model().A.copy(), CHAIN.full_model().B[:, 0]
    a[1, 1] -= 0.5 / 0.059
    scale = np.abs(rec.x_true).max(axis=0)
    for k in range(len(rec.t) - 1):
        x = _plain_rk4(a, b, rec.x_true[k], rec.i_applied[k], 0.05, 1e-3 / 20, 20)
        np.testing.assert_allclose(rec.x_true[k + 1] / scale, x / scale, rtol=0, atol=1e-12)


def test_friction_path_matches_an_ode_solver() -> None:
    """The RK4 path with viscous + Coulomb friction against solve_ivp between samples."""
    scenario = Scenario(duration=0.1, encoder_resolution=0.0, viscous_friction=2.0, coulomb_friction=0.3)
    rec = simulate_plant(CHAIN, scenario)
    a, b = CHAIN.full_model().A, CHAIN.full_model().B[:, 0]

    def rhs(_t: float, s: np.ndarray, current: float) -> np.ndarray:
        ds = a @ s + b * current
        ds[1] -= (2.0 * s[1] + 0.3 * np.tanh(s[1] / 1e-3)) / 0.059
        return ds

    x = np.zeros(8)
    scale = 1 + np.abs(rec.x_true).max()
    for k in range(len(rec.t) - 1):
        np.testing.assert_allclose(x, rec.x_true[k], rtol=0, atol=1e-7 * scale)
        x = scipy.integrate.solve_ivp(rhs, (0, 1e-3), x, args=(rec.i_applied[k],), rtol=1e-11, atol=1e-14, method="DOP853").y[:, -1]


def test_sensors_quantise_and_noise_the_current() -> None:
    rec = simulate_plant(CHAIN, Scenario(duration=0.5, encoder_resolution=1e-6, current_noise=0.01, seed=3))
    assert np.all(np.abs(rec.x_encoder - rec.x_true[:, 0]) <= 0.5e-6 + 1e-15)
    np.testing.assert_allclose(rec.x_encoder / 1e-6, np.round(rec.x_encoder / 1e-6), atol=1e-6)
    noise = rec.i_applied - rec.i_command
    assert 0.008 < np.std(noise) < 0.012
    assert rec.f_reac.shape == rec.t.shape


def test_reaction_force_is_the_first_spring_and_damper() -> None:
    rec = simulate_plant(CHAIN, Scenario(duration=0.3))
    x = rec.x_true
    want = 300.0 * (x[:, 0] - x[:, 2]) + 0.1 * (x[:, 1] - x[:, 3])
    np.testing.assert_allclose(rec.f_reac, want, rtol=1e-12, atol=1e-12)


def test_position_loop_tracks_the_reference() -> None:
    rec = simulate_plant(CHAIN, Scenario(duration=2.0))
    err = rec.reference - rec.x_true[:, 0]
    assert np.max(np.abs(err[500:])) < 0.3 * np.ptp(rec.reference)


def test_initial_offset_displaces_the_masses() -> None:
    rec = simulate_plant(CHAIN, Scenario(duration=0.1, initial_offset=0.002))
    np.testing.assert_allclose(rec.x_true[0, 2::2], [0.002 / 3, 0.004 / 3, 0.002])


def test_perturb_is_seeded_and_bounded() -> None:
    a = perturb(CHAIN, 0.1, np.random.default_rng(5))
    b = perturb(CHAIN, 0.1, np.random.default_rng(5))
    assert a == b
    ratios = np.array([*a.masses, *a.stiffness, *a.damping]) / np.array([*CHAIN.masses, *CHAIN.stiffness, *CHAIN.damping])
    assert np.all((ratios > 0.9) & (ratios < 1.1)) and np.any(np.abs(ratios - 1) > 0.01)
    assert perturb(CHAIN, 0.0, np.random.default_rng(0)) is CHAIN


def test_references_are_consistent_with_their_velocities() -> None:
    t = np.arange(0, 2, 1e-5)
    for ref in (multisine([0.01, 0.002], [1.0, 7.0]), chirp(0.003, 1.0, 20.0, 2.0), steps(0.004, 0.5)):
        numeric = np.gradient(ref.position(t), t)
        assert np.max(np.abs(numeric - ref.velocity(t))) < 1e-3 * np.max(np.abs(ref.velocity(t))) + 1e-9, ref.name


def test_metrics_on_known_errors() -> None:
    t = np.arange(0, 2, 1e-3)
    truth = np.column_stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)])  # p2p = 2
    tau = 0.1
    error = 0.5 * np.exp(-t / tau)  # 25 % of p2p at t = 0
    est = truth + error[:, None]
    m = metrics(t, truth, est, t_eval=1.0, band=5.0)
    # Leaves the 5 % band (0.1 absolute) at t = tau ln(5).
    assert math.isclose(m.convergence_time, tau * math.log(5.0), abs_tol=2e-3)
    assert math.isclose(m.max_error_pct[0], 100 * 0.5 * math.exp(-1.0 / tau) / np.ptp(truth[t >= 1.0, 0]), rel_tol=1e-6)
    assert m.worst_position_pct == m.max_error_pct[0]
    never = metrics(t, truth, truth + 1.0, band=5.0)
    assert never.convergence_time == math.inf


@pytest.mark.parametrize(
    ("changes", "message"),
    [({"duration": 0.0}, "duration must be a positive"), ({"mismatch": 1.5}, "mismatch must be < 1"),
     ({"current_noise": -1.0}, "current_noise must be a non-negative"), ({"sample_time": math.nan}, "sample_time"),
     # Both used to simulate: 1 s sampling ran the PD loop unstable (4.8 m after 3 s), a
     # duration under one sample gave an empty record.
     ({"sample_time": 1.0}, r"^sample_time must be in s \(at most 0.1 s\), got 1.0 \(milliseconds typed as seconds\? "
                            r"1 kHz is 0.001\)$"),
     ({"duration": 1e-4}, r"^duration must be at least one sample_time \(0.001 s\), got 0.0001 s: the record would "
                          r"have no samples$")],
)
def test_scenario_validates(changes: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Scenario(**changes)


def test_position_loop_for_chain_scales_with_mass() -> None:
    loop = PositionLoop.for_chain(CHAIN, bandwidth_hz=10.0)
    total = 0.059 + 3 * 0.019
    assert math.isclose(loop.kp, total * (2 * math.pi * 10) ** 2 / 6.43)


# ---------------------------------------------------------------- open loop and controllers of one's own


def test_open_loop_current_matches_scipy_dlsim_of_the_zoh_plant() -> None:
    """A current sequence drives the plant open loop; scipy's ZOH discretisation + dlsim agree."""
    import scipy.signal

    n = 300
    current = 0.2 * np.sin(2 * np.pi * 7.0 * np.arange(n) * 1e-3)
    rec = simulate_plant(CHAIN, Scenario(duration=0.3, encoder_resolution=0.0), current=current)
    full = CHAIN.full_model()
    a, b = full.A, full.B
    ad, bd, _, _, _ = scipy.signal.cont2discrete((a, b, np.eye(8), np.zeros((8, 1))), 1e-3, method="zoh")
    _, _, x = scipy.signal.dlsim((ad, bd, np.eye(8), np.zeros((8, 1)), 1e-3), current, x0=np.zeros(8))
    np.testing.assert_allclose(rec.x_true, x, rtol=0, atol=1e-10 * np.abs(x).max())
    np.testing.assert_array_equal(rec.i_command, current)


class _PD:
    """The position loop's PD law written out again as a user controller."""

    def __init__(self, loop: PositionLoop, ts: float) -> None:
        self.loop, self.ts = loop, ts
        self.alpha = math.exp(-loop.velocity_bandwidth * ts)
        self.seen: list[tuple[int, float, float]] = []

    def reset(self) -> None:
        self.v, self.last = 0.0, None
        self.seen.clear()

    def step(self, sample) -> float:  # type: ignore[no-untyped-def]
        self.seen.append((sample.k, sample.encoder, sample.previous_current))
        raw = 0.0 if self.last is None else (sample.encoder - self.last) / self.ts
        self.v = self.alpha * self.v + (1 - self.alpha) * raw
        self.last = sample.encoder
        u = self.loop.kp * (sample.reference - sample.encoder) + self.loop.kd * (sample.reference_velocity - self.v)
        return float(np.clip(u, -self.loop.current_limit, self.loop.current_limit))


def test_a_user_controller_sees_the_firmware_signals_and_drives_the_plant() -> None:
    scenario = Scenario(duration=0.4, current_noise=0.01, seed=2)
    pd = _PD(PositionLoop.for_chain(CHAIN), scenario.sample_time)
    builtin = simulate_plant(CHAIN, scenario)
    own = simulate_plant(CHAIN, scenario, controller=pd)
    np.testing.assert_array_equal(own.i_command, builtin.i_command)
    np.testing.assert_array_equal(own.x_true, builtin.x_true)
    ks, encoders, previous = zip(*pd.seen)
    assert list(ks) == list(range(len(own.t)))
    np.testing.assert_array_equal(encoders, own.x_encoder)
    np.testing.assert_array_equal(previous, np.concatenate([[0.0], own.i_command[:-1]]))


def test_drive_arguments_are_checked() -> None:
    scenario = Scenario(duration=0.01)
    with pytest.raises(ValueError, match="at most one of loop, current and controller"):
        simulate_plant(CHAIN, scenario, PositionLoop(), current=np.zeros(10))
    with pytest.raises(ValueError, match="current must be a 1-D sequence of 10 currents in A"):
        simulate_plant(CHAIN, scenario, current=np.zeros(9))
    with pytest.raises(ValueError, match="current must be finite"):
        simulate_plant(CHAIN, scenario, current=np.full(10, np.nan))

    class Broken:
        def reset(self) -> None:
            pass

        def step(self, sample) -> float:  # type: ignore[no-untyped-def]
            return math.nan

    with pytest.raises(ValueError, match="non-finite current"):
        simulate_plant(CHAIN, scenario, controller=Broken())


def test_metrics_on_an_empty_signal_is_a_clear_error() -> None:
    empty = np.zeros((0, 2))
    with pytest.raises(ValueError, match="t must be a non-empty 1-D array of sample times in s"):
        metrics(np.zeros(0), empty, empty)
