"""Identification of the chain from actuator data (arso.identify) on exactly simulated records.

The record: the paper's actuator (Table I: 0.059 kg, 6.43 N/A) driving three 0.019 kg
masses through springs of 300, 250, 350 N/m and dampers of 0.10, 0.08, 0.15 N s/m (the
paper gives no spring or damper values), free end, under a PD position loop on the encoder
(5 Hz, damping 0.7) plus a 40-tone multi-sine current of 0.5-120 Hz, 10 s at 1 kHz. The
full system is integrated exactly between samples (matrix exponential, held current).

Tolerances, fixed before measuring:
* model force at the true parameters vs the data's force: 1e-4 of peak-to-peak (only the
  cubic interpolation of the encoder between samples is approximate);
* noise-free fit from a 20 % wrong start: every parameter within 1e-3 relative;
* with encoder noise (0.3 µm RMS, about a 1 µm quantiser): within 1 % relative (the
  acceptance bound) and within 4 reported standard deviations.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import rigsim

from arso.identify import (UnexcitedRecordError, chain_parameters, identify, predicted_reaction_force,
                           reaction_force, validate_identification, with_parameters)
from arso.models import MassSpringChain

DT = 1e-3
N = 10_000
TRUE = MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0, 250.0, 350.0], [0.10, 0.08, 0.15])
PLANT = ("m1", "m2", "m3", "k0", "k1", "k2", "c0", "c1", "c2")
SIGNS = (1, -1, 1, -1, 1, -1, 1, -1, 1)
NOISE = 3e-7  # m RMS


def simulate(chain: MassSpringChain, noise: float, seed: int,
             current: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Encoder and current of the exact sampled-data experiment (see module notes).

    With ``current``, that current is played open loop instead (no position loop).
    """
    fm = chain.full_model(outputs=("x_a",))
    n = fm.nstates
    big = np.zeros((n + 1, n + 1))
    big[:n, :n] = fm.A * DT
    big[:n, n:] = fm.B * DT
    ex = scipy.linalg.expm(big)
    phi, gam = ex[:n, :n], ex[:n, n]
    rng = np.random.default_rng(seed)
    t = np.arange(N) * DT
    freqs = np.geomspace(0.5, 120.0, 40)
    phases = np.random.default_rng(0).uniform(0.0, 2.0 * np.pi, freqs.size)
    feedforward = 0.04 / np.sqrt(freqs.size) * np.sin(2 * np.pi * np.outer(t, freqs) + phases).sum(axis=1)
    feedforward *= np.minimum(t / 0.2, 1.0)
    total = chain.actuator_mass + sum(chain.masses)
    w = 2 * np.pi * 5.0
    kp, kd = total * w * w / chain.force_constant, 2 * 0.7 * w * total / chain.force_constant
    s = np.zeros(n)
    steps = N if current is None else current.size
    x = np.zeros(steps)
    i = np.zeros(steps)
    x_prev = 0.0
    for k in range(steps):
        x[k] = s[0] + noise * rng.standard_normal()
        i[k] = feedforward[k] - kp * x[k] - kd * (x[k] - x_prev) / DT if current is None else current[k]
        x_prev = x[k]
        s = phi @ s + gam * i[k]
    return x, i


@pytest.fixture(scope="module")
def clean() -> tuple[np.ndarray, np.ndarray]:
    return simulate(TRUE, 0.0, 1)


@pytest.fixture(scope="module")
def noisy() -> tuple[np.ndarray, np.ndarray]:
    return simulate(TRUE, NOISE, 1)


def start(extra: dict[str, float] | None = None) -> MassSpringChain:
    p = chain_parameters(TRUE)
    return with_parameters(TRUE, {**{n: p[n] * (1 + 0.2 * s) for n, s in zip(PLANT, SIGNS)}, **(extra or {})})


def truth(names: tuple[str, ...]) -> np.ndarray:
    p = chain_parameters(TRUE)
    return np.array([p[n] for n in names])


@pytest.mark.parametrize("source", ["dob", "actuator"])
def test_model_force_equals_data_force_at_the_truth(clean, source):
    x, i = clean
    data = reaction_force(x, i, DT, TRUE.actuator_mass, TRUE.force_constant, source=source)
    model = predicted_reaction_force(TRUE, x, i, DT, source=source)
    assert np.ptp(data) > 0.3  # the excitation moves the plant (N)
    assert np.max(np.abs(data - model)) <= 1e-4 * np.ptp(data)


def test_model_force_is_like_with_like_even_with_a_wrong_filter_mass(clean):
    # The DOB assumes 10 % too light an actuator: the data's f_hat is then not f_reac, but
    # the model goes through the same filter, so the two still agree.
    x, i = clean
    wrong = dict(mass=0.9 * TRUE.actuator_mass, force_constant=TRUE.force_constant)
    data = reaction_force(x, i, DT, source="dob", **wrong)
    model = predicted_reaction_force(TRUE, x, i, DT, source="dob", **wrong)
    right = reaction_force(x, i, DT, TRUE.actuator_mass, TRUE.force_constant)
    assert np.max(np.abs(data - right)) > 1e-2 * np.ptp(right)  # the wrong filter does differ
    assert np.max(np.abs(data - model)) <= 1e-4 * np.ptp(data)


def test_actuator_and_plant_share_one_unidentifiable_scale(clean):
    x, i = clean
    scaled = with_parameters(TRUE, {n: 1.3 * v for n, v in chain_parameters(TRUE).items()})
    filt = dict(mass=TRUE.actuator_mass, force_constant=TRUE.force_constant)
    a = predicted_reaction_force(TRUE, x, i, DT, **filt)
    b = predicted_reaction_force(scaled, x, i, DT, **filt)
    assert np.max(np.abs(a - b)) <= 1e-9 * np.ptp(a)
    with pytest.raises(ValueError, match="m_a and k_f cannot both be fitted"):
        identify(x, i, DT, TRUE, free=[*PLANT, "m_a", "k_f"])
    assert "k_f" not in identify(x, i, DT, TRUE, max_nfev=1).names  # the default keeps k_f


def test_recovers_parameters_20_percent_off_without_noise(clean):
    x, i = clean
    res = identify(x, i, DT, start({"m_a": 0.8 * TRUE.actuator_mass}))
    assert res.success, res.message
    assert res.names == ("m_a", *PLANT)  # the default: m_a and the chain, k_f from the data sheet
    err = res.params / truth(res.names) - 1.0
    assert np.max(np.abs(err)) <= 1e-3, dict(zip(res.names, err))
    # Every parameter is identifiable: full-rank, moderately conditioned Jacobian.
    assert res.singular_values.shape == (10,)
    assert res.condition < 1e4
    np.testing.assert_allclose(res.chain.masses, TRUE.masses, rtol=1e-3)
    assert res.chain.force_constant == TRUE.force_constant  # not free: untouched
    assert res.validation is None  # no holdout asked for


def test_actuator_mass_off_the_data_sheet_does_not_bend_a_spring(noisy):
    # The trap: with m_a 5 % off the data sheet and m_a held fixed, the fit explains the
    # wrong actuator inertia with a wrong first spring. The default fits m_a, and lands.
    x, i = noisy
    sheet = with_parameters(TRUE, {"m_a": 0.95 * TRUE.actuator_mass})
    # (The wrong model converges slowly: its fit uses the first half of the record.)
    fixed = identify(x[:5000], i[:5000], DT, sheet, free=PLANT, max_relative_std=None)
    assert abs(fixed.chain.stiffness[0] / TRUE.stiffness[0] - 1.0) > 0.02  # the trap is real on this record
    res = identify(x, i, DT, sheet)
    err = res.params / truth(res.names) - 1.0
    assert np.max(np.abs(err)) <= 0.01, dict(zip(res.names, err))
    assert abs(res.chain.stiffness[0] / TRUE.stiffness[0] - 1.0) <= 0.005


def test_holdout_fits_the_start_and_validates_on_the_end(noisy):
    x, i = noisy
    res = identify(x, i, DT, start({"m_a": 1.2 * TRUE.actuator_mass}), holdout=0.25)
    err = res.params / truth(res.names) - 1.0
    assert np.max(np.abs(err)) <= 0.01, dict(zip(res.names, err))
    v = res.validation
    assert v is not None and v.start == 7500 and v.measured.shape == v.predicted.shape == (2500,)
    np.testing.assert_allclose(v.t, np.arange(7500, N) * DT)
    # Held out, the identified chain predicts the force to the noise floor of the fit...
    assert v.error_rms < 1.5 * res.residual_rms
    assert v.error_percent == pytest.approx(100.0 * v.error_rms / np.sqrt(np.mean(v.measured**2)))
    assert v.error_max == pytest.approx(np.max(np.abs(v.error)))
    # The "measured" force is the reaction force a runtime on the identified actuator sees:
    # close to the true actuator's filter, not inflated by the start's 20 % mass error.
    rms = np.sqrt(np.mean(v.measured**2))
    true_filter = validate_identification(res.chain, x, i, DT, start=7500, mass=TRUE.actuator_mass)
    start_filter = validate_identification(res.chain, x, i, DT, start=7500, mass=1.2 * TRUE.actuator_mass)
    assert rms == pytest.approx(np.sqrt(np.mean(true_filter.measured**2)), rel=0.01)
    assert abs(np.sqrt(np.mean(start_filter.measured**2)) / rms - 1.0) > 0.05  # the check can tell them apart
    # ... and a chain 10 % off in one spring does visibly worse on the same window.
    wrong = validate_identification(with_parameters(res.chain, {"k1": 1.1 * res.chain.stiffness[1]}), x, i, DT,
                                    start=7500, mass=TRUE.actuator_mass)
    assert wrong.error_rms > 3.0 * v.error_rms


def test_refuses_records_that_do_not_excite_the_modes(clean):
    x, i = clean
    init = start()
    with pytest.raises(ValueError, match="does not excite the set-up .the current i_a is zero"):
        identify(np.zeros(N), np.zeros(N), DT, init)
    with pytest.raises(ValueError, match="encoder x_a never moves"):
        identify(np.full(N, 1e-3), i, DT, init)
    # A flat record has a type of its own (a ValueError), also when only the fitted part is flat.
    for flat_x, flat_i, holdout in ((np.zeros(N), np.zeros(N), 0.0), (np.full(N, 1e-3), i, 0.0),
                                    (np.r_[np.zeros(N - 100), x[-100:]], np.r_[np.zeros(N - 100), i[-100:]], 0.1)):
        with pytest.raises(UnexcitedRecordError, match="does not excite the set-up"):
            identify(flat_x, flat_i, DT, init, holdout=holdout)
    # A slow, small current sweep (0.1 A, 0.2-2 Hz, below the first mode) leaves the dampers
    # poorly determined under encoder noise: refused, with no infinite standard deviation.
    t = np.arange(2000) * DT
    slow = 0.1 * np.sin(2 * np.pi * (0.2 * t + 0.45 * t**2))
    xs, _ = simulate(TRUE, NOISE, 1, current=slow)
    with pytest.raises(ValueError, match="record a longer or larger excitation") as info:
        identify(xs, slow, DT, init)
    assert not isinstance(info.value, UnexcitedRecordError)  # it moves: the log's scale or timing may be at fault
    # Motion at the encoder's noise floor (a thousandth of the current): refused.
    xq, iq = simulate(TRUE, NOISE, 1, current=1e-3 * i[:2000])
    with pytest.raises(ValueError, match="record a longer or larger excitation"):
        identify(xq, iq, DT, init)


@pytest.mark.parametrize(
    "source, extra",
    [("dob", ()), ("actuator", ()), ("dob", ("m_a",))],
    ids=["dob", "actuator", "dob+actuator-mass"],
)
def test_recovers_parameters_20_percent_off_with_encoder_noise(noisy, source, extra):
    x, i = noisy
    names = PLANT + extra
    init = start({"m_a": 1.2 * TRUE.actuator_mass} if extra else None)
    res = identify(x, i, DT, init, free=names, source=source)
    assert res.success, res.message
    want = truth(names)
    err = res.params / want - 1.0
    assert np.max(np.abs(err)) <= 0.01, dict(zip(names, err))
    assert np.all(np.isfinite(res.std)) and np.all(res.std > 0.0)
    assert np.all(np.abs(res.params - want) <= 4.0 * res.std), dict(zip(names, (res.params - want) / res.std))
    c = res.correlation
    np.testing.assert_allclose(c, c.T, atol=1e-12)
    np.testing.assert_allclose(np.diag(c), 1.0, atol=1e-12)
    assert np.all(np.abs(c) <= 1.0 + 1e-12)
    # The residual is the filtered encoder noise: same order as the force noise floor.
    floor = np.std(reaction_force(x, i, DT, TRUE.actuator_mass, TRUE.force_constant, source=source)
                   - reaction_force(simulate(TRUE, 0.0, 1)[0], i, DT, TRUE.actuator_mass, TRUE.force_constant,
                                    source=source))
    assert 0.3 * floor < res.residual_rms < 3.0 * floor


def test_parameter_names_round_trip():
    p = chain_parameters(TRUE)
    assert list(p) == ["m_a", "k_f", "m1", "m2", "m3", "k0", "k1", "k2", "c0", "c1", "c2", "k_g", "c_g"]
    assert with_parameters(TRUE, p) == TRUE
    changed = with_parameters(TRUE, {"k1": 123.0, "k_g": 5.0})
    assert changed.stiffness == (300.0, 123.0, 350.0) and changed.ground_stiffness == 5.0
    with pytest.raises(ValueError, match="unknown parameter 'k9'"):
        with_parameters(TRUE, {"k9": 1.0})


def test_argument_errors(clean):
    x, i = clean
    with pytest.raises(ValueError, match="i_a must have the shape of x_a"):
        identify(x, i[:-1], DT, TRUE)
    with pytest.raises(ValueError, match="x_a must be finite"):
        identify(np.where(np.arange(N) == 5, np.nan, x), i, DT, TRUE)
    with pytest.raises(ValueError, match="x_a must be a 1-D array"):
        reaction_force(x.reshape(2, -1), i.reshape(2, -1), DT, 0.059, 6.43)
    with pytest.raises(ValueError, match="dt must be finite and positive"):
        identify(x, i, 0.0, TRUE)
    with pytest.raises(ValueError, match="free: unknown parameter 'mass1'"):
        identify(x, i, DT, TRUE, free=["mass1"])
    zero_damper = with_parameters(TRUE, {"c1": 0.0})
    with pytest.raises(ValueError, match="'c1' is zero"):
        identify(x, i, DT, zero_damper, free=["c1"])
    with pytest.raises(ValueError, match="source must be 'dob' or 'actuator'"):
        reaction_force(x, i, DT, 0.059, 6.43, source="encoder")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="skip and holdout must leave"):
        identify(x, i, DT, TRUE, skip=N)
    with pytest.raises(ValueError, match="holdout must be a fraction of the record in"):
        identify(x, i, DT, TRUE, holdout=1.0)
    with pytest.raises(ValueError, match="start must be a sample index"):
        validate_identification(TRUE, x, i, DT, start=N)
    with pytest.raises(ValueError, match="prediction_gain must be finite and positive"):
        identify(x, i, DT, TRUE, prediction_gain=-1.0)
    with pytest.raises(TypeError, match="initial must be a MassSpringChain"):
        identify(x, i, DT, (0.059, 6.43))  # type: ignore[arg-type]


def test_four_mass_rig_from_a_3_s_chirp_every_parameter_20_percent_off():
    # The log comes from tests/rigsim.py (solve_ivp on the continuous plant, the drive's own PD
    # loop, 1 um encoder), which shares nothing with arso's discretisation.
    masses, stiffness, damping = (0.019,) * 4, (300.0, 250.0, 350.0, 280.0), (0.10, 0.08, 0.15, 0.12)
    run = rigsim.run(rigsim.Rig(0.059, 6.43, masses, stiffness, damping), rigsim.chirp(2e-3, 0.5, 60.0, 3.0, DT))
    rig = MassSpringChain(0.059, 6.43, masses, stiffness, damping)
    x, i = run.x_enc, run.i_cmd
    p = chain_parameters(rig)
    names = ["m_a"] + [f"m{j + 1}" for j in range(4)] + [f"k{j}" for j in range(4)] + [f"c{j}" for j in range(4)]
    sheet = with_parameters(rig, {n: p[n] * (1.0 + 0.2 * (-1) ** j) for j, n in enumerate(names)})
    res = identify(x, i, DT, sheet)
    assert res.names == tuple(names)
    err = {n: v / p[n] - 1.0 for n, v in res.as_dict().items()}
    assert max(abs(e) for n, e in err.items() if n[0] in "mk") <= 0.01, err  # masses and springs
    assert max(abs(e) for n, e in err.items() if n[0] == "c") <= 0.05, err
