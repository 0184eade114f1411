"""The test rig simulator checked against physics it must obey (not against arso)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import scipy.linalg

import rigsim


def _rig(**kw: object) -> rigsim.Rig:
    base: dict[str, object] = dict(actuator_mass=0.059, force_constant=6.43, masses=(0.019, 0.019),
                                   stiffness=(300.0, 300.0), damping=(0.1, 0.1))
    base.update(kw)
    return rigsim.Rig(**base)  # type: ignore[arg-type]


def test_two_body_frequency_and_rigid_mode() -> None:
    rig = _rig(masses=(0.02,), stiffness=(400.0,), damping=(0.0,))
    w = np.sort(np.abs(np.linalg.eigvals(rig.linear_matrix())))
    assert w[:2] == pytest.approx([0.0, 0.0], abs=1e-6)
    assert w[2:] == pytest.approx([math.sqrt(400.0 * (1 / 0.059 + 1 / 0.02))] * 2, rel=1e-12)


def test_ground_spring_removes_rigid_mode() -> None:
    w = np.abs(np.linalg.eigvals(_rig(ground_stiffness=50.0).linear_matrix()))
    assert w.min() > 1.0


def test_one_interval_matches_matrix_exponential() -> None:
    rig = _rig(current_limit=1e9)
    rr = rigsim.run(rig, np.full(2, 1e-3))
    a = rig.linear_matrix()
    n = a.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a
    aug[rig.n + 1, n] = rig.force_constant * rr.i_applied[0] / rig.actuator_mass
    y1 = scipy.linalg.expm(aug * rig.sample_time)[:n, n]
    assert rr.positions[1] == pytest.approx(y1[: rig.n + 1], abs=1e-15, rel=1e-9)
    assert rr.velocities[1] == pytest.approx(y1[rig.n + 1 :], abs=1e-12, rel=1e-9)


def test_momentum_balance_and_quantised_encoder() -> None:
    """A free chain's momentum is the impulse of the applied current; the encoder reads whole counts."""
    rig = _rig(current_noise=0.01, encoder_resolution=1e-6)
    rr = rigsim.run(rig, rigsim.chirp(1e-3, 1.0, 20.0, 0.4, rig.sample_time), seed=3)
    m = np.array((rig.actuator_mass, *rig.masses))
    momentum = rr.velocities[-1] @ m
    impulse = rig.force_constant * rig.sample_time * rr.i_applied[:-1].sum()
    assert momentum == pytest.approx(impulse, rel=1e-7, abs=1e-12)
    counts = rr.x_enc / rig.encoder_resolution
    assert np.all(np.abs(counts - np.round(counts)) < 1e-9)
    assert np.std(rr.i_applied - rr.i_cmd) == pytest.approx(0.01, rel=0.2)


def test_position_loop_tracks_a_slow_reference() -> None:
    rig = _rig()
    r = rigsim.multisine([1e-3], [1.0], 1.0, rig.sample_time)
    rr = rigsim.run(rig, r)
    assert np.abs(rr.x_enc - r).max() < 0.15e-3


def test_coulomb_friction_dissipates() -> None:
    """With friction the same command leaves less momentum than its impulse."""
    rig = _rig(coulomb_friction=0.2)
    rr = rigsim.run(rig, rigsim.multisine([1e-3], [2.0], 0.3, rig.sample_time))
    m = np.array((rig.actuator_mass, *rig.masses))
    impulse = rig.force_constant * rig.sample_time * rr.i_applied[:-1].sum()
    friction_impulse = impulse - rr.velocities[-1] @ m
    assert abs(friction_impulse) > 1e-4


def test_current_limit_clips_the_command() -> None:
    rig = _rig(current_limit=0.5)
    rr = rigsim.run(rig, np.full(50, 5e-3))
    assert rr.i_cmd.max() == 0.5


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize(("unit", "counts"), [("m", False), ("um", False), ("um", True)])
def test_log_section_reads_back_si(tmp_path, suffix: str, unit: str, counts: bool) -> None:
    rig = _rig(encoder_resolution=2e-6)
    rr = rigsim.run(rig, rigsim.chirp(1e-3, 1.0, 10.0, 0.05, rig.sample_time))
    cols = {"t": "time", "x_a": "enc", "i_a": "iq_ref"}
    path = rigsim.write_log(rr, tmp_path / f"log{suffix}", position_unit=unit, current_unit="mA", time_unit="ms",
                            columns=cols, laser=[2], counts=counts)
    section = rigsim.log_section(rig, position_unit=unit, current_unit="mA", time_unit="ms", columns=cols, counts=counts)
    if suffix == ".npz":
        with np.load(path) as z:
            data = {k: np.asarray(z[k], dtype=float) for k in z.files}
    else:
        with path.open() as fh:
            rows = list(csv.DictReader(fh))
        data = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    assert list(data) == ["time", "enc", "iq_ref", "laser2"]
    for key, si in (("t", rr.t), ("x_a", rr.x_enc), ("i_a", rr.i_cmd)):
        spec = section[key]
        assert data[spec["column"]] * spec["scale"] == pytest.approx(si, rel=1e-12, abs=1e-15)
    laser_scale = 1.0 if counts else section["x_a"]["scale"]  # counts logs keep the laser in m
    assert data["laser2"] * laser_scale == pytest.approx(rr.positions[:, 2], rel=1e-12, abs=1e-15)
