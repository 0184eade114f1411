"""arso.excitation: the chirp, its file, and the peak current it predicts."""

from __future__ import annotations

import csv
import pathlib

import numpy as np
import pytest

from arso.excitation import excitation
from arso.models import MassSpringChain
from arso.setup_file import Setup


def _setup(stiffness: float = 300.0, ts: float = 1e-3) -> Setup:
    return Setup(ts, MassSpringChain(0.059, 6.43, [0.019, 0.019], [stiffness] * 2, [0.1] * 2), 1e-6)


def test_chirp_sweeps_the_band_and_starts_and_ends_at_rest() -> None:
    e = excitation(_setup(), duration=2.0, amplitude=1e-3, band=(1.0, 20.0))
    assert len(e.t) == 2000 and e.t[1] == pytest.approx(1e-3)
    assert abs(e.position[0]) < 1e-12 and abs(e.position[-1]) < 1e-5 and np.abs(e.position).max() <= 1e-3 + 1e-15
    # The instantaneous frequency from zero crossings in the middle matches the linear sweep.
    mid = (e.t > 0.9) & (e.t < 1.1)
    crossings = np.flatnonzero(np.diff(np.sign(e.position[mid])) != 0)
    f_mid = len(crossings) / 2 / 0.2
    assert f_mid == pytest.approx(1.0 + 19.0 * 0.5, rel=0.1)
    np.testing.assert_allclose(e.velocity[1:-1], np.gradient(e.position, e.t)[1:-1], atol=0.02 * np.abs(e.velocity).max())


def test_peak_current_of_a_rigid_chain_is_the_total_inertia() -> None:
    """With stiff springs the chain moves as one body: i = (m_a + sum m) a / k_f."""
    e = excitation(_setup(stiffness=1e5, ts=1e-4), duration=1.0, amplitude=1e-3, band=(1.0, 10.0))
    accel = np.gradient(e.velocity, e.t)
    expected = (0.059 + 0.038) * np.abs(accel).max() / 6.43
    assert e.peak_current == pytest.approx(expected, rel=0.02)
    assert e.peak_force == pytest.approx(6.43 * e.peak_current)


def test_file_has_t_r_v_columns(tmp_path: pathlib.Path) -> None:
    e = excitation(_setup(), duration=0.5)
    path = e.write(tmp_path / "ref.csv")
    with path.open() as fh:
        lines = [line for line in fh if not line.startswith("#")]
    rows = list(csv.DictReader(lines))
    assert list(rows[0]) == ["t", "r", "v_r"] and len(rows) == 500
    np.testing.assert_allclose([float(r["r"]) for r in rows], e.position)


@pytest.mark.parametrize(("kw", "match"), [
    (dict(duration=0.01), "duration must be at least 20 samples"),
    (dict(amplitude=0.0), "amplitude must be a positive length in m"),
    (dict(band=(10.0, 5.0)), "band must be"),
    (dict(band=(1.0, 600.0)), "the Nyquist frequency"),
])
def test_bad_arguments(kw: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        excitation(_setup(), **kw)
