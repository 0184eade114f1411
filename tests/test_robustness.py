"""Robustness analysis (arso.robustness, arso.plot_robustness).

The true loop's matrices are checked against the compiled runtime itself: the physics of a
perturbed chain under the PD loop is simulated exactly, the designed estimator is run on
its encoder and current, and the estimation error must equal the state-space prediction.
Then the derivation's claims are tested: in a cascade the estimator's eigenvalues are the
nominal design's whatever the mismatch, the loop is block-triangular; with estimate
feedback it is not.

Tolerances, fixed before measuring: runtime vs state space 1e-9 of the peak error;
characteristic polynomials 1e-9 relative (eigenvalues themselves are not compared: the DOB
and RFOB poles coincide at exp(-628 Ts), a cluster of multiplicity 3 to 6 that rounding
splits by eps^(1/m)); structural zeros and the estimator block's independence of the
true parameters exact (bitwise).
"""

from __future__ import annotations

import io

import numpy as np
import pytest
import scipy.linalg

from arso.designs import DOBParams, RFOBParams, design_arso
from arso.identify import chain_parameters, with_parameters
from arso.kalman_design import kalman_encoder
from arso.lag import design_lag_compensated
from arso.models import MassSpringChain
from arso.plot_robustness import plot_eigenvalue_cloud, plot_histogram
from arso.robustness import (CHUNK, MAX_FULL_VERTICES, VERTEX_SUBSET, _full_models, interval_vertices, augmented_system,
                             pd_loop,
                             relative_intervals, robustness)

DT = 1e-3
NOMINAL = MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0, 250.0, 350.0], [0.10, 0.08, 0.15])
TRUE = with_parameters(NOMINAL, {"m_a": 0.065, "k_f": 6.1, "m2": 0.021, "k1": 230.0, "c0": 0.12})
POLES = np.array([-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j, -100 + 150j, -100 - 150j])
SMALL = {"k0": (270.0, 330.0), "m1": (0.017, 0.021), "k_f": (6.0, 6.8), "c1": (0.06, 0.10)}


def designs() -> dict[str, object]:
    return {
        "plant-predictor": design_arso(NOMINAL, POLES, DT, form="predictor"),
        "plant-current-dob3-rfob-corrections": design_arso(
            NOMINAL, POLES, DT, form="current", dob=DOBParams(0.059, 6.43, 628.0, 3),
            rfob=RFOBParams(mass_error=0.002, force_constant_error=0.1, viscous=0.05)),
        "lag-compensated": design_lag_compensated(NOMINAL, POLES, DT),
        "full-view": design_arso(NOMINAL, np.concatenate([POLES, [-120.0, -140.0]]), DT, view="full"),
        "encoder-kalman": kalman_encoder(NOMINAL, DT),
    }


DESIGNS = designs()


def run_physics(chain: MassSpringChain, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact ZOH physics under the PD loop of the nominal chain: states, encoder, current."""
    kp, kd = pd_loop(NOMINAL)
    fm = chain.full_model(outputs=("x_a",))
    n = fm.nstates
    big = np.zeros((n + 1, n + 1))
    big[:n, :n] = fm.A * DT
    big[:n, n:] = fm.B * DT
    ex = scipy.linalg.expm(big)
    s = np.zeros(n)
    S, x, i = np.zeros((r.size, n)), np.zeros(r.size), np.zeros(r.size)
    prev = 0.0
    for k in range(r.size):
        S[k], x[k] = s, s[0]
        i[k] = r[k] - kp * x[k] - kd * (x[k] - prev) / DT
        prev = x[k]
        s = ex[:n, :n] @ s + ex[:n, n] * i[k]
    return S, x, i


@pytest.mark.parametrize("name", list(DESIGNS))
def test_augmented_system_reproduces_the_runtime(name):
    design = DESIGNS[name]
    rng = np.random.default_rng(3)
    t = np.arange(3000) * DT
    r = 0.05 * np.sin(2 * np.pi * 7 * t) + 0.03 * np.sin(2 * np.pi * 23 * t + 1) + 0.01 * rng.standard_normal(t.size)
    S, x, i = run_physics(TRUE, r)
    est = design.build()
    if design.dob is None:
        x_hat = est.run(np.column_stack([x, np.zeros_like(x), i]), x[:, None])
    else:
        x_hat = est.run(x, i)["x_hat"]
    system = augmented_system(design, TRUE)
    names = TRUE.full_state_names()
    obs = [j for j, nm in enumerate(design.state_names) if nm in names]
    assert system.names == tuple(design.state_names[j] for j in obs)
    want = S[:, [names.index(design.state_names[j]) for j in obs]] - x_hat[:, obs]
    Z = np.zeros(system.nstates)
    got = np.zeros_like(want)
    truth = np.zeros_like(want)
    for k in range(t.size):
        got[k] = system.C_err @ Z + system.D_err[:, 0] * r[k]
        truth[k] = system.C_true @ Z
        Z = system.A @ Z + system.B[:, 0] * r[k]
    assert np.max(np.abs(truth - S[:, [names.index(n) for n in system.names]])) <= 1e-12
    assert np.max(np.abs(want)) > 0.0
    assert np.max(np.abs(got - want)) <= 1e-9 * np.max(np.abs(want))


@pytest.mark.parametrize("name", ["plant-predictor", "plant-current-dob3-rfob-corrections", "lag-compensated"])
def test_cascade_estimator_block_does_not_depend_on_the_true_parameters(name):
    design = DESIGNS[name]
    chains = (NOMINAL, TRUE, with_parameters(NOMINAL, {"k2": 420.0, "m3": 0.015, "m_a": 0.05}))
    blocks = []
    z = np.array([0.3 + 0.2j, 0.9 - 0.4j, -0.5 + 0.1j, 1.1 + 0.05j])
    for chain in chains:
        system = augmented_system(design, chain)
        assert system.cascade
        phys, est = system.physical, slice(system.physical.stop, system.nstates)
        A = system.A
        assert np.all(A[phys, est] == 0.0)  # block lower-triangular, exactly
        blocks.append(A[est, est])
        # Within the estimator: DOB -> RFOB -> observer, each fed only from upstream.
        b = system.blocks
        assert np.all(A[b["dob"], b["rfob"]] == 0.0) and np.all(A[b["dob"], b["observer"]] == 0.0)
        assert np.all(A[b["rfob"], b["observer"]] == 0.0)
        # det(zI - A) = det(zI - A_physical) det(zI - A_estimator) (no eigenvalue splitting issue).
        for zz in z:
            whole = np.linalg.det(zz * np.eye(A.shape[0]) - A)
            parts = (np.linalg.det(zz * np.eye(phys.stop) - A[phys, phys])
                     * np.linalg.det(zz * np.eye(A.shape[0] - phys.stop) - A[est, est]))
            assert abs(whole - parts) <= 1e-9 * abs(whole)
    for other in blocks[1:]:
        np.testing.assert_array_equal(other, blocks[0])  # bitwise: no true parameter enters
    b = augmented_system(design, TRUE).blocks
    np.testing.assert_allclose(augmented_system(design, TRUE).A[b["observer"], b["observer"]], design.error_matrix,
                               rtol=0.0, atol=1e-12 * np.max(np.abs(design.error_matrix)))
    p = np.exp(-design.dob.bandwidth * DT)
    dob_block = augmented_system(design, TRUE).A[b["dob"], b["dob"]]
    np.testing.assert_allclose(np.poly(dob_block), np.poly([p] * design.dob.order), atol=1e-12)
    assert augmented_system(design, TRUE).A[b["rfob"], b["rfob"]][0, 0] == pytest.approx(
        np.exp(-design.rfob.bandwidth * DT), rel=1e-14)


def test_feedback_through_the_estimate_couples_plant_and_estimator():
    design = DESIGNS["plant-predictor"]
    # Velocity feedback on the estimated plant velocities: damping through the actuator.
    F = np.zeros(design.nstates)
    F[1::2] = 0.5
    zero = augmented_system(design, TRUE, feedback=np.zeros(design.nstates))
    plain = augmented_system(design, TRUE)
    np.testing.assert_array_equal(zero.A, plain.A)
    assert zero.cascade
    coupled = augmented_system(design, TRUE, feedback=F)
    assert not coupled.cascade
    phys, est = coupled.physical, slice(coupled.physical.stop, coupled.nstates)
    assert np.max(np.abs(coupled.A[phys, est])) > 0.0
    res_fb = robustness(design, SMALL, samples=30, feedback=F)
    res = robustness(design, SMALL, samples=30)
    assert not res_fb.cascade and res.cascade
    assert np.ptp(res.estimator_radius) <= 1e-12  # cascade: fixed
    assert np.ptp(res_fb.radius) > 1e-6  # feedback: the loop's radius moves with the parameters


def test_robustness_result():
    design = DESIGNS["plant-predictor"]
    res = robustness(design, SMALL, samples=50, seed=7)
    nv = 2 ** len(SMALL)
    assert res.names == tuple(SMALL)
    assert res.samples.shape == (50 + nv, 4) and res.is_vertex.sum() == nv and not res.is_vertex[:50].any()
    low = np.array([v[0] for v in SMALL.values()])
    high = np.array([v[1] for v in SMALL.values()])
    corners = res.samples[res.is_vertex]
    assert np.all((corners == low) | (corners == high))
    assert len({tuple(c) for c in corners}) == nv
    draws = res.samples[~res.is_vertex]
    assert np.all((draws >= low) & (draws <= high))
    again = robustness(design, SMALL, samples=50, seed=7)
    np.testing.assert_array_equal(again.samples, res.samples)
    np.testing.assert_array_equal(again.radius, res.radius)
    assert not np.array_equal(robustness(design, SMALL, samples=50, seed=8).samples[:50], draws)
    # Cascade: the estimator radius is the nominal error matrix's (above the DOB/RFOB's
    # 0.53), in every case; the loop radius is the larger of plant and estimator.
    rho_e = np.max(np.abs(np.linalg.eigvals(design.error_matrix)))
    np.testing.assert_allclose(res.estimator_radius, rho_e, rtol=1e-10)
    for row in (0, res.worst_index, res.samples.shape[0] - 1):
        system = augmented_system(design, with_parameters(NOMINAL, dict(zip(res.names, res.samples[row]))))
        rho_p = np.max(np.abs(np.linalg.eigvals(system.A[system.physical, system.physical])))
        assert res.radius[row] == pytest.approx(max(rho_p, rho_e), rel=1e-10)
    assert res.worst_radius == res.radius.max()
    assert res.worst_parameters == dict(zip(res.names, res.samples[res.worst_index]))
    assert res.worst_error_gain == res.error_gain.max()
    np.testing.assert_allclose(res.abscissa, np.log(res.radius) / DT)
    assert res.fraction_stable == 1.0 and res.stable.all()
    assert res.eigenvalues.shape == (res.samples.shape[0], augmented_system(design, NOMINAL).nstates)


def test_robustness_result_prints_short_with_units():
    design = DESIGNS["plant-predictor"]
    res = robustness(design, SMALL, samples=500, seed=7)
    # The repr of a dataclass printed every array: 516 cases made thousands of lines.
    text = repr(res)
    assert "\n" not in text and len(text) < 300
    assert text.startswith("RobustnessResult(516 cases (16 vertices) of 4 parameters k0, m1, k_f, c1; stable 100.0%")
    lines = res.summary().splitlines()
    assert lines[0] == "cases: 516, loop stable in 100.0%"
    assert lines[1].endswith("(mismatch cannot move it: the estimator does not act on the plant)")
    worst = res.worst_error_parameters
    assert lines[-1] == (f"worst error-gain case: k0={worst['k0']:.4g} N/m, m1={worst['m1']:.4g} kg, "
                         f"k_f={worst['k_f']:.4g} N/A, c1={worst['c1']:.4g} N s/m")
    F = np.zeros(design.nstates)
    F[1::2] = 0.5
    coupled = robustness(design, SMALL, samples=0, feedback=F)
    assert coupled.summary().splitlines()[1].endswith("(the estimate acts on the plant: largest over the cases)")


def test_lag_compensation_removes_the_error_at_the_nominal_parameters():
    plain = robustness(DESIGNS["plant-predictor"], SMALL, samples=5, vertices=False)
    lag = robustness(DESIGNS["lag-compensated"], SMALL, samples=5, vertices=False)
    assert plain.nominal_error_gain > 0.3  # the uncompensated DOB/RFOB lag
    assert lag.nominal_error_gain < 0.01
    assert np.all(lag.error_gain > lag.nominal_error_gain)  # any mismatch adds error


def test_vertex_subset_beyond_twelve_parameters():
    rng = np.random.default_rng(0)
    full = interval_vertices(MAX_FULL_VERTICES, rng)
    assert full.shape == (2**MAX_FULL_VERTICES, MAX_FULL_VERTICES)
    p = MAX_FULL_VERTICES + 1
    sub = interval_vertices(p, rng)
    assert sub.shape == (VERTEX_SUBSET, p)
    assert len({r.tobytes() for r in sub}) == VERTEX_SUBSET
    assert not sub[0].any() and sub[1].all()
    for j in range(p):
        one = np.zeros(p, dtype=bool)
        one[j] = True
        assert (sub == one).all(axis=1).any() and (sub == ~one).all(axis=1).any()


def test_relative_intervals_and_errors():
    iv = relative_intervals(NOMINAL, 0.1)
    assert list(iv) == ["m_a", "k_f", "m1", "m2", "m3", "k0", "k1", "k2", "c0", "c1", "c2"]
    assert iv["k1"] == pytest.approx((225.0, 275.0))
    design = DESIGNS["plant-predictor"]
    with pytest.raises(ValueError, match="fraction must be in"):
        relative_intervals(NOMINAL, 1.5)
    with pytest.raises(ValueError, match="unknown parameter 'kk'"):
        robustness(design, {"kk": (1.0, 2.0)})
    with pytest.raises(ValueError, match=r"intervals\['k0'\] must be finite with 0 <= low <= high"):
        robustness(design, {"k0": (330.0, 270.0)})
    with pytest.raises(ValueError, match="samples must be non-negative"):
        robustness(design, SMALL, samples=-1)
    with pytest.raises(ValueError, match="nothing to evaluate"):
        robustness(design, SMALL, samples=0, vertices=False)
    with pytest.raises(TypeError, match="design must have attribute 'sample_time'"):
        augmented_system(object(), NOMINAL)
    with pytest.raises(ValueError, match="feedback must have 6 entries"):
        augmented_system(design, NOMINAL, feedback=[1.0])
    # Frequencies beyond Nyquist alias (a grid in rad/s typed as Hz was evaluated silently),
    # and a loop that is not two gains failed in tuple unpacking.
    with pytest.raises(ValueError, match=r"^frequencies must be in Hz, from 0 to the Nyquist frequency 1/\(2 Ts\) = "
                                         r"500 Hz, got 600, -1 \(rad/s given as Hz\? divide by 2 pi\)$"):
        robustness(design, SMALL, samples=2, frequencies=[10.0, 600.0, -1.0, 400.0])
    robustness(design, SMALL, samples=2, vertices=False, frequencies=[0.0, 500.0])  # both ends are fine
    with pytest.raises(ValueError, match=r"^loop must be 'auto', None or the PD gains \(k_p, k_d\) in A/m and A s/m, "
                                         r"got \(1.0,\)$"):
        robustness(design, SMALL, samples=2, loop=(1.0,))
    with pytest.raises(ValueError, match=r"^loop gains \(k_p, k_d\) must be finite"):
        augmented_system(design, NOMINAL, loop=(1.0, float("nan")))


@pytest.mark.parametrize("quantity", ["radius", "abscissa", "estimator_radius", "error_gain"])
def test_histogram_plot(quantity):
    res = robustness(DESIGNS["plant-predictor"], SMALL, samples=20)
    fig = plot_histogram(res, quantity)
    ax = fig.axes[0]
    assert "(" in ax.get_xlabel() and ax.get_ylabel() == "number of cases" and ax.get_title()
    assert sum(p.get_height() for p in ax.patches) == res.radius.size
    fig.savefig(io.BytesIO(), format="png")
    with pytest.raises(ValueError, match="quantity must be one of"):
        plot_histogram(res, "gain")  # type: ignore[arg-type]


def test_eigenvalue_cloud_plot():
    from matplotlib.figure import Figure

    res = robustness(DESIGNS["plant-predictor"], SMALL, samples=20)
    for domain, xlabel in (("z", "Re z (-)"), ("s", "Re s (1/s)")):
        fig = plot_eigenvalue_cloud(res, domain=domain)
        ax = fig.axes[0]
        assert ax.get_xlabel() == xlabel and ax.get_title()
        fig.savefig(io.BytesIO(), format="png")
    own = Figure()
    ax = own.add_subplot()
    assert plot_eigenvalue_cloud(res, ax=ax) is own
    with pytest.raises(ValueError, match="domain must be 'z' or 's'"):
        plot_eigenvalue_cloud(res, domain="w")  # type: ignore[arg-type]


def test_eigenvalue_cloud_legend_keys_are_opaque():
    # The cloud is drawn faint (alpha 0.3, size 4); its legend keys were as faint and could not be told apart.
    res = robustness(DESIGNS["plant-predictor"], SMALL, samples=20)
    legend = plot_eigenvalue_cloud(res).axes[0].get_legend()
    keys = {text.get_text(): handle for text, handle in zip(legend.get_texts(), legend.legend_handles)}
    for label in ("Monte Carlo", "vertices"):
        assert keys[label].get_alpha() == 1.0 and keys[label].get_sizes()[0] >= 16.0, label


def test_results_are_bit_identical_for_any_number_of_jobs():
    # More cases than one task holds, so two workers really split them.
    design = DESIGNS["lag-compensated"]
    one = robustness(design, SMALL, samples=CHUNK + 40, seed=3, jobs=1)
    two = robustness(design, SMALL, samples=CHUNK + 40, seed=3, jobs=2)
    assert one.samples.shape[0] > CHUNK
    for field in ("samples", "radius", "estimator_radius", "error_gain", "eigenvalues"):
        np.testing.assert_array_equal(getattr(one, field), getattr(two, field), err_msg=field)
    with pytest.raises(ValueError, match="jobs must be a positive whole number"):
        robustness(design, SMALL, samples=2, jobs=0)


@pytest.mark.parametrize("jobs", [1, 2])
def test_on_case_gives_the_total_before_any_case_and_never_changes_it(jobs):
    calls = []
    res = robustness(DESIGNS["lag-compensated"], SMALL, samples=CHUNK + 40, seed=3, jobs=jobs,
                     on_case=lambda done, total: calls.append((done, total)))
    total = CHUNK + 40 + 2 ** len(SMALL)  # the draws and every vertex of the four intervals
    assert res.samples.shape[0] == total
    assert calls == [(0, total), (CHUNK, total), (total, total)]


def test_batched_models_equal_the_chain_models():
    chains = [NOMINAL, with_parameters(NOMINAL, {"k2": 420.0, "m3": 0.015, "m_a": 0.05, "k_g": 12.0, "c_g": 0.3})]
    values = np.array([list(chain_parameters(c).values()) for c in chains])
    A, B = _full_models(values, NOMINAL.nmasses)
    for c, chain in enumerate(chains):
        fm = chain.full_model(outputs=("x_a",))
        np.testing.assert_array_equal(A[c], fm.A)
        np.testing.assert_array_equal(B[c], fm.B[:, 0])


def test_error_gain_matches_the_direct_frequency_response():
    # The sweep's modal evaluation against AugmentedSystem.frequency_response, case by case.
    design = DESIGNS["lag-compensated"]
    res = robustness(design, SMALL, samples=6, seed=11, vertices=False)
    for row in range(6):
        system = augmented_system(design, with_parameters(NOMINAL, dict(zip(res.names, res.samples[row]))))
        G_err, G_true = system.frequency_response(res.frequencies)
        want = np.max(np.max(np.abs(G_err), axis=0) / np.max(np.abs(G_true), axis=0))
        assert res.error_gain[row] == pytest.approx(want, rel=1e-8)


def test_eigenvalue_cloud_legend_sits_in_the_emptiest_corner():
    """The legend (placed by counting points, not by matplotlib's slow ``"best"``) covers the
    fewest drawn eigenvalues of the four corners, counted on the drawn figure."""
    res = robustness(DESIGNS["plant-predictor"], SMALL, samples=200)
    fig = plot_eigenvalue_cloud(res)
    fig.savefig(io.BytesIO(), format="png")
    ax = fig.axes[0]
    points = np.concatenate([res.eigenvalues.ravel(), res.nominal_eigenvalues.ravel()])
    shown = ax.transData.transform(np.column_stack([points.real, points.imag]))
    legend = ax.get_legend()
    covered = legend.get_window_extent().count_contains(shown)
    counts = {}
    for loc in ("upper right", "upper left", "lower left", "lower right"):
        legend.set_loc(loc)
        fig.canvas.draw()
        counts[loc] = legend.get_window_extent().count_contains(shown)
    assert covered == min(counts.values()), (covered, counts)
    assert max(counts.values()) > min(counts.values())  # the choice mattered here


def test_emptiest_corner_counts_points_in_the_view():
    from matplotlib.figure import Figure

    from arso.plot_robustness import _emptiest_corner

    ax = Figure().add_subplot()
    ax.set_xlim(0.0, 10.0)
    ax.set_ylim(0.0, 10.0)
    x = np.array([9.0, 1.0, 1.0, 9.5, 20.0])
    y = np.array([9.0, 9.0, 1.0, 9.5, 1.0])  # the last one is outside the view
    assert _emptiest_corner(ax, x, y) == "lower right"
    assert _emptiest_corner(ax, np.array([5.0]), np.array([5.0])) == "upper right"  # a tie: "best"'s order
