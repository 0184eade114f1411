"""The paper's experiment (Table I) in simulation: replica, figures, comparison and report.

Table I gives the actuator (0.059 kg, 6.43 N/A), three 0.019 kg masses, both observer
bandwidths (628 rad/s) and the sample time (1 ms). It does not give the springs and
dampers: this replica assumes 300 N/m and 0.1 N s/m on every link with a free far end
(plant modes near 9, 25 and 36 Hz with the actuator held), and shows how the results move
when those guesses are halved or doubled.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import pathlib
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arso.compare import (SCENARIOS, Comparison, DesignEstimator, compare, estimators, pending_identifications, scenario_suite,
                          store_identifications)
from arso.designs import PAPER_M, paper_error_matrix
from arso.models import MassSpringChain
from arso.parallel import check_jobs, iter_calls
from arso.simulate import Estimator, Record, Scenario, SimulationResult, chirp, multisine, simulate, steps

__all__ = [
    "TABLE_I",
    "ASSUMED_STIFFNESS",
    "ASSUMED_DAMPING",
    "TARGET_MAX_ERROR_PCT",
    "TARGET_CONVERGENCE_S",
    "BEST_ARSO",
    "paper_chain",
    "paper_m_eigenvalues",
    "replica_scenario",
    "identified_chain",
    "Replica",
    "replicate",
]

#: Table I of the paper.
TABLE_I: dict[str, Any] = {
    "actuator_mass": 0.059,
    "force_constant": 6.43,
    "masses": (0.019, 0.019, 0.019),
    "g_reac": 628.0,
    "g_dist": 628.0,
    "sample_time": 1e-3,
}
#: Springs and dampers the paper does not give (assumptions of this replica), N/m and N s/m.
ASSUMED_STIFFNESS = (300.0, 300.0, 300.0)
ASSUMED_DAMPING = (0.1, 0.1, 0.1)
#: The paper's claims: at most 1.2% of peak-to-peak error after convergence, converged within 0.2 s.
TARGET_MAX_ERROR_PCT = 1.2
TARGET_CONVERGENCE_S = 0.2
#: The ARSO variant held to those claims.
BEST_ARSO = "ARSO lag-compensated"


def paper_chain(stiffness_scale: float = 1.0, damping_scale: float = 1.0) -> MassSpringChain:
    """The set-up of Table I with the assumed springs and dampers, optionally scaled.

    Parameters
    ----------
    stiffness_scale : float, optional
        Factor on every assumed spring.
    damping_scale : float, optional
        Factor on every assumed damper.

    Returns
    -------
    MassSpringChain

    Examples
    --------
    >>> paper_chain().masses
    (0.019, 0.019, 0.019)
    """
    return MassSpringChain(
        TABLE_I["actuator_mass"], TABLE_I["force_constant"], TABLE_I["masses"],
        tuple(stiffness_scale * k for k in ASSUMED_STIFFNESS), tuple(damping_scale * c for c in ASSUMED_DAMPING),
    )


def paper_m_eigenvalues(chain: MassSpringChain) -> list[dict[str, Any]]:
    """Eigenvalues of the paper's error matrix (eq. 14) with its printed ``M``, under each reading.

    The paper's ``M`` has 8 entries (the full actuator + 3-mass system) and
    ``L = [1 0 … 0]``; which state ``L`` selects and which sign eq. 14 carries are not
    unambiguous, so every combination is evaluated.

    Parameters
    ----------
    chain : MassSpringChain
        The set-up (three masses).

    Returns
    -------
    list of dict
        ``reading``, ``max_real`` (rad/s; the observer is stable only if negative) and
        ``slowest`` (the two eigenvalues nearest the imaginary axis).
    """
    k0, c0 = chain.stiffness[0], chain.damping[0]
    readings: list[tuple[str, Any, int]] = [
        ("L selects x1, states [x_a, v_a, x1, ...]", chain, 2),
        ("L selects x_a (literal [1 0 ... 0])", chain, 0),
        ("L selects x1, states [x1, v1, ..., x_a, v_a]", chain.full_model(order="plant-first"), 0),
    ]
    out = []
    for label, system, observed in readings:
        for convention in ("paper", "opposite"):
            a = paper_error_matrix(system, PAPER_M, stiffness=k0, damping=c0, observed=observed, convention=convention)
            eig = np.linalg.eigvals(a)
            order = np.argsort(-eig.real)
            out.append({"reading": f"{label}, {convention} sign", "max_real": float(eig.real.max()), "slowest": [complex(e) for e in eig[order[:2]]]})
    return out


def replica_scenario(**changes: Any) -> Scenario:
    """The replica's experiment: the paper's "arbitrary motion" as a three-tone multisine,
    with the masses displaced 2 mm at the start (so convergence is visible), 2 s long.

    Parameters
    ----------
    **changes
        Scenario fields to override.

    Returns
    -------
    Scenario
    """
    base = Scenario(name="paper replica", initial_offset=0.002, duration=2.0, sample_time=TABLE_I["sample_time"])
    return base.with_(**changes)


def identified_chain(record: Record, nominal: MassSpringChain) -> MassSpringChain:
    """Chain parameters fitted to an identification record (see :mod:`arso.identify`).

    Parameters
    ----------
    record : Record
        An excitation experiment on the set-up.
    nominal : MassSpringChain
        Starting point of the fit.

    Returns
    -------
    MassSpringChain
        The fitted chain.
    """
    from arso.identify import identify

    # The default fit: m_a and the chain; k_f stays at its data-sheet value (with force and
    # motion measured only at the actuator, k_f and a common scale of every mass, spring
    # and damper cannot be told apart: docs/design.md, "Identifiability").
    return identify(record.x_encoder, record.i_command, record.scenario.sample_time, nominal).chain


@dataclass(frozen=True)
class Replica:
    """Everything :func:`replicate` computed, and where it wrote it.

    Parameters
    ----------
    chain : MassSpringChain
        The assumed set-up.
    replica : SimulationResult
        The replica run (all estimators).
    experiments : tuple of (str, SimulationResult)
        Other amplitudes and frequencies (the paper's Fig. 5).
    sensitivity : tuple of dict
        Best ARSO variant's accuracy with the assumed springs/dampers scaled.
    paper_m : tuple of dict
        The paper's printed ``M`` under each reading (:func:`paper_m_eigenvalues`).
    comparison : Comparison
        Every estimator on the scenario suite.
    files : dict of str to pathlib.Path
        What was written.
    seconds : float
        Wall time.
    """

    chain: MassSpringChain
    replica: SimulationResult
    experiments: tuple[tuple[str, SimulationResult], ...]
    sensitivity: tuple[dict[str, Any], ...]
    paper_m: tuple[dict[str, Any], ...]
    comparison: Comparison
    files: dict[str, pathlib.Path] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def best(self) -> dict[str, float]:
        """The best ARSO variant's replica metrics against the paper's claims."""
        m = self.replica.metrics[BEST_ARSO]
        return {"worst_position_pct": m.worst_position_pct, "convergence_time": m.convergence_time}

    @property
    def meets_claims(self) -> bool:
        """Whether the best ARSO variant meets the paper's 1.2% and 0.2 s on the replica."""
        b = self.best
        return b["worst_position_pct"] <= TARGET_MAX_ERROR_PCT and b["convergence_time"] <= TARGET_CONVERGENCE_S


def _experiments(duration: float) -> list[tuple[str, Scenario]]:
    return [
        ("larger, slower", replica_scenario(name="larger, slower", duration=duration, initial_offset=0.0, reference=multisine([0.008, 0.003], [0.8, 3.0]))),
        ("faster", replica_scenario(name="faster", duration=duration, initial_offset=0.0, reference=multisine([0.0015, 0.0008, 0.0004], [5.0, 12.0, 22.0]))),
        ("chirp 1-30 Hz", replica_scenario(name="chirp", duration=duration, initial_offset=0.0, reference=chirp(0.002, 1.0, 30.0, duration))),
        ("steps", replica_scenario(name="steps", duration=duration, initial_offset=0.0, reference=steps(0.004, 0.8))),
    ]


def replicate(
    out: str | pathlib.Path | None = None,
    *,
    seeds: Sequence[int] = (0, 1, 2),
    scenarios: Sequence[str] = SCENARIOS,
    duration: float = 2.0,
    identify: bool = True,
    progress: bool = False,
    figures: bool = True,
    jobs: int | None = None,
) -> Replica:
    """Runs the replica, the other experiments, the sensitivity study and the comparison.

    Parameters
    ----------
    out : path, optional
        Directory for figures (PNG), ``table.md``, ``table.csv``, ``summary.json`` and
        ``report.md``; nothing is written when omitted.
    seeds : sequence of int, optional
        Seeds of each comparison scenario.
    scenarios : sequence of str, optional
        Comparison scenarios (see :data:`arso.compare.SCENARIOS`).
    duration : float, optional
        Length of every run, s.
    identify : bool, optional
        Include the identified-then-ARSO method (an identification experiment per run).
    progress : bool, optional
        Progress bars on standard error.
    figures : bool, optional
        Draw the figures (needs matplotlib) when ``out`` is given.
    jobs : int, optional
        Worker processes for the figures, the identifications, the sensitivity study and
        the comparison (default: the number of cores, :func:`arso.parallel.default_jobs`);
        the result does not depend on it.

    Returns
    -------
    Replica
    """
    check_jobs(jobs)
    start = time.perf_counter()
    chain = paper_chain()
    methods = estimators(chain, TABLE_I["sample_time"], identify=identified_chain if identify else None)
    bar = _progress(progress, 3 + len(scenarios) * len(seeds))
    best_only = [m for m in methods if m.name == BEST_ARSO]
    scenario = replica_scenario(duration=duration)
    suite = scenario_suite(Scenario(duration=duration), seeds, scenarios)
    experiments = tuple((label, simulate(chain, best_only, sc)) for label, sc in _experiments(duration))
    directory = None if out is None else pathlib.Path(out)
    # One pool for the work that needs no comparison: every identification once (the longest
    # first), then the figures of the best variant alone and the sensitivity study.
    figure_work: list[tuple[str, Any, Callable[[], Any]]] = []
    if identify:
        import scipy.signal  # noqa: F401  (the fits filter with it: imported once, before the workers fork)
    if figures and directory is not None:
        import matplotlib.pyplot  # noqa: F401  (once, here: the workers inherit it)

        drawn = _early_figures(simulate(chain, best_only, scenario), experiments, best_only[0])
        figure_work = [("figure", key, functools.partial(_draw, key, make, directory)) for key, make in drawn.items()]
    fits = pending_identifications(chain, [scenario, *suite], methods)
    work: list[tuple[str, Any, Callable[[], Any]]] = [
        *[("identification", key, call) for key, call in fits],
        *figure_work,
        *[("sensitivity", scales, functools.partial(_sensitivity_row, (*scales, duration))) for scales in SENSITIVITY_SCALES],
    ]
    results = iter_calls([call for _, _, call in work], jobs)
    done: list[tuple[tuple[str, Any, Callable[[], Any]], Any]] = [(item, next(results)) for item in work[:len(fits)]]
    store_identifications((key, fit) for (_, key, _), fit in done)
    bar(1)
    # With the fits, the comparison (the replica run with it, as one more scenario) and its
    # summary plot run here while the workers draw; alone, it gets the workers. Its runs
    # are seeded each, so the numbers are the same either way.
    overlap = bool(figure_work) and check_jobs(jobs) > 1
    runs = compare(chain, [scenario, *suite], methods, progress=False, on_run=lambda: bar(1), jobs=1 if overlap else jobs)
    replica = runs.results[0]
    comparison = Comparison(runs.rows[len(replica.metrics):], runs.results[1:])
    files: dict[str, pathlib.Path] = {}
    if directory is not None and figures:
        from arso.plotting import plot_summary

        files["summary_plot"] = _draw("summary_plot", lambda: plot_summary(comparison), directory)
    done += zip(work[len(fits):], list(results))
    files |= {key: path for (kind, key, _), path in done if kind == "figure"}
    sensitivity = tuple(row for (kind, _, _), row in done if kind == "sensitivity")
    result = Replica(chain, replica, experiments, sensitivity, tuple(paper_m_eigenvalues(chain)), comparison)
    if directory is not None:
        result = dataclasses.replace(result, files=_write(result, directory) | files)
    bar(1, close=True)
    return dataclasses.replace(result, seconds=time.perf_counter() - start)


def _progress(enabled: bool, total: int) -> Callable[..., None]:
    if not enabled:
        return lambda n=1, close=False: None
    from tqdm import tqdm

    bar = tqdm(total=total, desc="arso paper", unit="run")

    def update(n: int = 1, close: bool = False) -> None:
        bar.update(n)
        if close:
            bar.close()

    return update


#: (stiffness scale, damping scale) of the sensitivity study's set-ups.
SENSITIVITY_SCALES = ((0.5, 1.0), (1.0, 1.0), (2.0, 1.0), (1.0, 0.5), (1.0, 2.0))


def _sensitivity_row(task: tuple[float, float, float]) -> dict[str, Any]:
    """The best ARSO and the encoder Kalman filter on the replica of one rescaled set-up."""
    ks, cs, duration = task
    chain = paper_chain(ks, cs)
    methods = estimators(chain, TABLE_I["sample_time"], include=[BEST_ARSO, "Kalman on encoder"])
    res = simulate(chain, methods, replica_scenario(duration=duration))
    modes = chain.natural_frequencies("plant") / (2 * math.pi)
    return {
        "stiffness_scale": ks, "damping_scale": cs, "plant_modes_hz": [round(float(f), 1) for f in modes],
        **{f"{name}: worst_position_pct": res.metrics[name].worst_position_pct for name in res.metrics},
        **{f"{name}: convergence_time": res.metrics[name].convergence_time for name in res.metrics},
    }


def _fmt_time(t: float) -> str:
    return "never" if not math.isfinite(t) else f"{t:.3f} s"


def _report(r: Replica) -> str:
    b = r.best
    lines = [
        "# arso: the paper's experiment in simulation",
        "",
        f"Set-up: Table I (actuator {TABLE_I['actuator_mass']} kg, {TABLE_I['force_constant']} N/A, three "
        f"{TABLE_I['masses'][0]} kg masses, g = 628 rad/s for DOB and RFOB, Ts = 1 ms). Springs "
        f"{ASSUMED_STIFFNESS} N/m and dampers {ASSUMED_DAMPING} N s/m are assumptions (not in the paper); "
        f"plant modes {', '.join(f'{f:.1f}' for f in r.chain.natural_frequencies('plant') / (2 * math.pi))} Hz.",
        "",
        "## The paper's claims, best ARSO variant",
        "",
        f"{BEST_ARSO} on the replica (2 mm initial offset of the masses, multisine motion): worst position error "
        f"after {r.replica.metrics[BEST_ARSO].t_eval:g} s = **{b['worst_position_pct']:.3f}% of peak-to-peak** "
        f"(claim: at most {TARGET_MAX_ERROR_PCT}%), convergence into the 5% band in **{_fmt_time(b['convergence_time'])}** "
        f"(claim: {TARGET_CONVERGENCE_S} s). {'Both claims hold.' if r.meets_claims else 'NOT MET: see the numbers.'}",
        "",
        "## All estimators on the replica run",
        "",
        "| method | worst position error (% p2p) | worst velocity error (% p2p) | convergence |",
        "|---|---|---|---|",
    ]
    for name, m in r.replica.metrics.items():
        lines.append(f"| {name} | {m.worst_position_pct:.3f} | {float(np.max(m.max_error_pct[1::2])):.3f} | {_fmt_time(m.convergence_time)} |")
    lines += ["", "## The paper's printed M", "",
              "The paper's M = [0.3 0.1 0.3 0.3 0.1 0.2 3 3]' with eq. 14, on the assumed set-up:", "",
              "| reading | max Re(λ) (rad/s) | slowest eigenvalues |", "|---|---|---|"]
    for row in r.paper_m:
        slow = ", ".join(f"{z.real:.2f}{z.imag:+.2f}i" for z in row["slowest"])
        lines.append(f"| {row['reading']} | {row['max_real']:.2f} | {slow} |")
    lines += ["", "None of the readings is stable on this set-up (the paper reports −18.51 ± 1.92i); its springs are unknown, "
              "so the printed gain cannot be checked, only the pole specification can be reused.", "",
              "## Sensitivity to the assumed springs and dampers", "",
              "| springs × | dampers × | plant modes (Hz) | " + f"{BEST_ARSO} worst pos. % | conv. | Kalman on encoder worst pos. % |",
              "|---|---|---|---|---|---|"]
    for row in r.sensitivity:
        lines.append(f"| {row['stiffness_scale']} | {row['damping_scale']} | {row['plant_modes_hz']} | "
                     f"{row[f'{BEST_ARSO}: worst_position_pct']:.3f} | {_fmt_time(row[f'{BEST_ARSO}: convergence_time'])} | "
                     f"{row['Kalman on encoder: worst_position_pct']:.3f} |")
    lines += ["", "## Comparison (worst position error % p2p / convergence, worst over seeds)", "", r.comparison.to_markdown(),
              "", "Other experiments (Fig. 5): " + "; ".join(f"{label}: {res.metrics[BEST_ARSO].worst_position_pct:.2f}%" for label, res in r.experiments), ""]
    return "\n".join(lines)


def _summary_json(r: Replica) -> dict[str, Any]:
    return {
        "best_arso": BEST_ARSO, **r.best, "meets_claims": r.meets_claims,
        "replica": {name: {"worst_position_pct": m.worst_position_pct, "convergence_time": m.convergence_time} for name, m in r.replica.metrics.items()},
        "comparison": {f"{m} | {s}": {"worst_position_pct": v[0], "convergence_time": v[1]} for (m, s), v in r.comparison.summary().items()},
    }


def _write(r: Replica, out: pathlib.Path) -> dict[str, pathlib.Path]:
    out.mkdir(parents=True, exist_ok=True)
    files = {"report": out / "report.md", "table_md": out / "table.md", "table_csv": out / "table.csv", "summary": out / "summary.json"}
    files["table_md"].write_text(r.comparison.to_markdown())
    files["table_csv"].write_text(r.comparison.to_csv())
    files["summary"].write_text(json.dumps(_summary_json(r), indent=2, default=lambda v: None if isinstance(v, float) and not math.isfinite(v) else str(v)))
    files["report"].write_text(_report(r))
    return files


def _early_figures(replica: SimulationResult, experiments: Sequence[tuple[str, SimulationResult]],
                   best: Estimator) -> dict[str, Callable[[], Any]]:
    """The figures that show the best variant alone (its run on the replica and the other
    experiments), as calls that draw them, the slowest first."""
    from arso.plotting import plot_estimates, plot_experiments, plot_reaction_force

    dob, rfob = (best.design.dob, best.design.rfob) if isinstance(best, DesignEstimator) else (None, None)
    return {
        "fig5": lambda: plot_experiments(experiments, BEST_ARSO),
        "fig4": lambda: plot_estimates(replica, BEST_ARSO),
        "reaction_force": lambda: plot_reaction_force(replica, BEST_ARSO, dob, rfob),
    }


def _draw(key: str, make: Callable[[], Any], out: pathlib.Path) -> pathlib.Path:
    """Draws a figure and saves it as ``out/key.png``."""
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{key}.png"
    fig = make()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
