"""Every estimator on the same scenarios, scored the same way.

The methods: the open-loop model (gain zero, the floor), the ARSO in the paper's form
(continuous design, discretised), the ARSO designed in discrete time, the lag-compensated
ARSO, the Kalman-tuned lag-compensated ARSO, the identified-then-ARSO, and the two
estimators people would otherwise use on the same sensors: a steady-state Kalman filter on
the encoder, with and without an actuator disturbance state.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import io
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from arso.designs import DOBParams, ObserverDesign, RFOBParams, design_arso, design_paper_form
from arso.kalman_design import NoiseModel, kalman_encoder, kalman_reaction
from arso.lag import design_lag_compensated
from arso.models import MassSpringChain
from arso.parallel import check_jobs, parallel_calls, parallel_map
from arso.simulate import EstimateTrace, Estimator, PositionLoop, Record, Scenario, SimulationResult, simulate
from arso.scenario import NOMINAL, describe, seeded_plant


__all__ = [
    "PAPER_SLOWEST_POLES",
    "modal_poles",
    "paper_poles",
    "DesignEstimator",
    "IdentifiedEstimator",
    "SCENARIOS",
    "REFERENCE_MOVING_MASS",
    "REFERENCE_FORCE_CONSTANT",
    "estimators",
    "scenario_levels",
    "scenario_suite",
    "ComparisonRow",
    "Comparison",
    "compare",
]

#: The slowest error eigenvalues the paper reports for its observer, rad/s.
PAPER_SLOWEST_POLES = (-18.51 + 1.92j, -18.51 - 1.92j)


def _plant_modes(chain: MassSpringChain) -> NDArray[np.complex128]:
    """Open-loop plant-side poles (actuator held), slowest mode first."""
    if not isinstance(chain, MassSpringChain):
        raise TypeError(f"chain must be a MassSpringChain, got {type(chain).__name__}")
    poles = np.linalg.eigvals(chain.plant_model().A).astype(np.complex128)
    return poles[np.lexsort((poles.imag, np.abs(poles)))]


def modal_poles(chain: MassSpringChain, slowest_real: float = PAPER_SLOWEST_POLES[0].real) -> list[complex]:
    """Error poles that keep each plant mode's frequency and damp it to a real part of at most ``slowest_real``.

    Moving a lightly damped mode only leftwards needs little gain, so the observer stays
    robust to model error and to the reaction force observer's lag; every error still
    decays at least as fast as ``exp(slowest_real t)`` (the paper's −18.51 rad/s).

    Parameters
    ----------
    chain : MassSpringChain
        Nominal set-up.
    slowest_real : float, optional
        Largest allowed real part, rad/s (negative).

    Returns
    -------
    list of complex
        ``2N`` continuous poles, rad/s.

    Raises
    ------
    TypeError
        If ``chain`` is not a MassSpringChain.
    ValueError
        If ``slowest_real`` is not negative.

    Examples
    --------
    >>> import numpy as np
    >>> import arso
    >>> chain = arso.MassSpringChain(0.12, 8.0, masses=[0.05, 0.04], stiffness=[800.0, 500.0], damping=[0.2, 0.1])
    >>> np.round(arso.modal_poles(chain, slowest_real=-30.0), 2)
    array([-30. -78.67j, -30. +78.67j, -30.-179.71j, -30.+179.71j])
    """
    if not slowest_real < 0:
        raise ValueError(f"slowest_real must be negative, got {slowest_real}")
    return [complex(min(p.real, slowest_real), p.imag) for p in _plant_modes(chain)]


def paper_poles(chain: MassSpringChain, slowest: Sequence[complex] = PAPER_SLOWEST_POLES, others_real: float = -25.0) -> list[complex]:
    """Error poles with the paper's slowest pair in place of the slowest plant mode.

    The remaining modes keep their frequency, damped to a real part of at most
    ``others_real``. This is the paper's specification ("slowest eigenvalues
    −18.51 ± 1.92i"); note that it moves the first plant mode (about 56 rad/s for the
    default set-up) to 1.92 rad/s, which takes a large gain.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal set-up.
    slowest : sequence of two complex, optional
        The slowest pair, rad/s.
    others_real : float, optional
        Largest real part of the other poles, rad/s.

    Returns
    -------
    list of complex
        ``2N`` continuous poles, rad/s.

    Raises
    ------
    TypeError
        If ``chain`` is not a MassSpringChain.

    Examples
    --------
    >>> chain = MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    >>> [round(p.real, 2) for p in paper_poles(chain)]
    [-18.51, -18.51, -25.0, -25.0, -25.0, -25.0]
    """
    modes = _plant_modes(chain)
    return list(slowest) + [complex(min(p.real, others_real), p.imag) for p in modes[len(slowest):]]


def _plant_columns(state_names: Sequence[str], nmasses: int) -> list[int]:
    names = list(state_names)
    wanted = [f"{s}{j}" for j in range(1, nmasses + 1) for s in ("x", "v")]
    missing = [w for w in wanted if w not in names]
    if missing:
        raise ValueError(f"design states {names} lack plant states {missing}")
    return [names.index(w) for w in wanted]


@dataclass(frozen=True)
class DesignEstimator:
    """An :class:`~arso.designs.ObserverDesign` run in the Rust runtime on a record.

    Parameters
    ----------
    name : str
        Label in tables and plots.
    design : ObserverDesign
        The design (reaction-force output with DOB/RFOB, or encoder output).
    dtype : {"float64", "float32"}, optional
        Runtime scalar.
    """

    name: str
    design: ObserverDesign
    dtype: Literal["float64", "float32"] = "float64"

    def estimate(self, record: Record) -> EstimateTrace:
        """Runs the runtime on ``record.x_encoder`` and ``record.i_command``.

        Parameters
        ----------
        record : Record
            The simulated experiment.

        Returns
        -------
        EstimateTrace
        """
        runtime: Any = self.design.build(self.dtype)  # the encoder and estimator runtimes differ in run()
        columns = _plant_columns(self.design.state_names, record.true_chain.nmasses)
        if self.design.output == "x_a":
            n = len(record.t)
            u = np.column_stack([record.x_encoder, np.zeros(n), record.i_command])
            x_hat = np.asarray(runtime.run(u, record.x_encoder), dtype=float)
            return EstimateTrace(x_hat[:, columns])
        out = runtime.run(record.x_encoder, record.i_command)
        return EstimateTrace(np.asarray(out["x_hat"], dtype=float)[:, columns], np.asarray(out["f_reac"], dtype=float), out["status"])


@dataclass(frozen=True)
class IdentifiedEstimator:
    """Identify the chain on the (true) set-up from an excitation experiment, then design on it.

    The identification sees only that experiment's encoder and current (its own
    simulation of the same true plant, with a different seed), as an engineer would.

    Parameters
    ----------
    name : str
        Label.
    nominal : MassSpringChain
        Starting point of the fit (the data-sheet values).
    design : callable
        ``design(chain) -> ObserverDesign`` applied to the identified chain.
    identify : callable
        ``identify(record, nominal) -> MassSpringChain``.
    """

    name: str
    nominal: MassSpringChain
    design: Callable[[MassSpringChain], ObserverDesign]
    identify: Callable[[Record, MassSpringChain], MassSpringChain]

    def estimate(self, record: Record) -> EstimateTrace:
        """Identifies on a separate experiment with the record's true plant, then runs the design.

        Parameters
        ----------
        record : Record
            The scenario run to estimate.

        Returns
        -------
        EstimateTrace
        """
        chain = _identified(self.identify, self.nominal, record.true_chain, record.scenario)
        key = (self.design, chain)
        if key not in _DESIGNED:  # the runs that share a set-up and conditions share the fit and its design
            _DESIGNED[key] = self.design(chain)
        return DesignEstimator(self.name, _DESIGNED[key]).estimate(record)


_IDENTIFIED: dict[tuple[Any, ...], MassSpringChain] = {}
_DESIGNED: dict[tuple[Callable[[MassSpringChain], ObserverDesign], MassSpringChain], ObserverDesign] = {}


def _identification_key(identify: Callable[[Record, MassSpringChain], MassSpringChain], nominal: MassSpringChain,
                        true: MassSpringChain, scenario: Scenario) -> tuple[Any, ...]:
    """What an identification depends on: the fit, its start, the true set-up and the conditions."""
    return (identify, nominal, true, scenario.viscous_friction, scenario.coulomb_friction, scenario.current_noise,
            scenario.encoder_resolution, scenario.sample_time)


def _identification_run(
    identify: Callable[[Record, MassSpringChain], MassSpringChain], nominal: MassSpringChain, true: MassSpringChain, scenario: Scenario
) -> MassSpringChain:
    """The identification experiment: a 2 s chirp on the true set-up under the scenario's
    friction and noise, with its own fixed seed, from 0.5 Hz to 60 Hz or 1.5 times the
    nominal chain's highest mode if that is higher (at most a quarter of the sampling rate),
    and the fit on its record."""
    from arso.simulate import chirp, simulate_plant

    top = min(max(60.0, 1.5 * float(np.max(nominal.natural_frequencies("full"))) / (2 * math.pi)), 0.25 / scenario.sample_time)
    experiment = Scenario(name="identification", reference=chirp(0.003, 0.5, top, 2.0), duration=2.0,
                          sample_time=scenario.sample_time, viscous_friction=scenario.viscous_friction,
                          coulomb_friction=scenario.coulomb_friction, current_noise=scenario.current_noise,
                          encoder_resolution=scenario.encoder_resolution, seed=1000)
    return identify(simulate_plant(true, experiment), nominal)


def _identified(
    identify: Callable[[Record, MassSpringChain], MassSpringChain], nominal: MassSpringChain, true: MassSpringChain, scenario: Scenario
) -> MassSpringChain:
    """The identified chain (:func:`_identification_run`), cached per set-up and conditions,
    since repeating the same experiment would give the same fit."""
    key = _identification_key(identify, nominal, true, scenario)
    if key not in _IDENTIFIED:
        _IDENTIFIED[key] = _identification_run(identify, nominal, true, scenario)
    return _IDENTIFIED[key]


def pending_identifications(chain: MassSpringChain, scenarios: Sequence[Scenario],
                             methods: Sequence[Estimator]) -> list[tuple[tuple[Any, ...], Callable[[], MassSpringChain]]]:
    """The distinct identifications the methods will ask for on these scenarios and that are
    not cached yet, as (key, call); those with Coulomb friction (the slowest) first."""
    pending: dict[tuple[Any, ...], Callable[[], MassSpringChain]] = {}
    for method in methods:
        if not isinstance(method, IdentifiedEstimator):
            continue
        for sc in scenarios:
            true = seeded_plant(chain, sc)[0]
            key = _identification_key(method.identify, method.nominal, true, sc)
            if key not in _IDENTIFIED and key not in pending:
                pending[key] = functools.partial(_identification_run, method.identify, method.nominal, true, sc)
    return sorted(pending.items(), key=lambda item: item[0][4] == 0)  # item[0][4]: Coulomb friction


def store_identifications(fits: Iterable[tuple[tuple[Any, ...], MassSpringChain]]) -> None:
    _IDENTIFIED.update(fits)


def _dob_for(chain: MassSpringChain, dob: DOBParams) -> DOBParams:
    """The DOB settings with the actuator values of ``chain`` (an identified chain has its own)."""
    return dataclasses.replace(dob, mass=chain.actuator_mass, force_constant=chain.force_constant)


def _designed(name: str, make: Callable[[], ObserverDesign]) -> Estimator:
    return DesignEstimator(name, make())


def _open_loop(design: ObserverDesign) -> ObserverDesign:
    return dataclasses.replace(design, method="open-loop", k=np.zeros_like(design.k), requested_poles=None,
                               achieved_poles=np.linalg.eigvals(design.phi).astype(np.complex128), placement=None)


def estimators(
    chain: MassSpringChain,
    dt: float = 1e-3,
    *,
    slowest_real: float = PAPER_SLOWEST_POLES[0].real,
    noise: NoiseModel | None = None,
    dob: DOBParams | None = None,
    rfob: RFOBParams | None = None,
    identify: Callable[[Record, MassSpringChain], MassSpringChain] | None = None,
    include: Iterable[str] | None = None,
) -> list[Estimator]:
    """The standard set of estimators for a chain, all designed on its nominal parameters.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal set-up.
    dt : float, optional
        Sample time, s.
    slowest_real : float, optional
        Largest real part of the pole-placed ARSO variants' error poles (see
        :func:`modal_poles`; default the paper's −18.51 rad/s). One variant uses the
        paper's slowest pair itself (:func:`paper_poles`).
    noise : NoiseModel, optional
        Noise levels for the Kalman designs.
    dob, rfob : DOBParams, RFOBParams, optional
        DOB and RFOB settings (default the paper's 628 rad/s, second-order DOB).
    identify : callable, optional
        ``identify(record, nominal) -> MassSpringChain``; adds "identified + ARSO lag/Kalman" and
        "identified + Kalman on encoder + disturbance".
    include : iterable of str, optional
        Only these names.

    Returns
    -------
    list of Estimator
        In table order.
    """
    poles = modal_poles(chain, slowest_real)
    dob = dob if dob is not None else DOBParams(chain.actuator_mass, chain.force_constant)
    rfob = rfob if rfob is not None else RFOBParams()
    filter_poles = [complex(-dob.bandwidth)] * (dob.order + 1)

    def lagged(c: MassSpringChain, p: Sequence[complex]) -> ObserverDesign:
        return design_lag_compensated(c, list(p) + filter_poles, dt, form="current", hold="foh", dob=_dob_for(c, dob), rfob=rfob)

    def kalman_lag(c: MassSpringChain) -> ObserverDesign:
        return kalman_reaction(c, dt, form="current", hold="foh", lag=True, noise=noise, dob=_dob_for(c, dob), rfob=rfob)

    @functools.cache
    def plain() -> ObserverDesign:
        return design_arso(chain, poles, dt, form="current", hold="foh", dob=dob, rfob=rfob)

    def paper_form() -> ObserverDesign:
        # Predictor on purpose: the paper's continuous observer sampled as it is, x_hat[k+1] from f_hat[k]
        # (the replica of its design path); every other row uses the current form, arso's default.
        return design_paper_form(chain, poles, view="plant").discretize(dt, hold="zoh", form="predictor", dob=dob, rfob=rfob)

    def kalman_disturbance(c: MassSpringChain) -> ObserverDesign:
        return kalman_encoder(c, dt, form="current", disturbance=True, noise=noise)

    # Designed only when asked for (the Kalman designs solve Riccati equations).
    makers: list[tuple[str, Callable[[], ObserverDesign]]] = [
        ("open-loop model", lambda: _open_loop(plain())),
        ("ARSO paper form (zoh)", paper_form),
        ("ARSO discrete (foh)", plain),
        ("ARSO lag-compensated", lambda: lagged(chain, poles)),
        ("ARSO lag, paper's slowest poles", lambda: lagged(chain, paper_poles(chain))),
        ("ARSO lag + Kalman gain", lambda: kalman_lag(chain)),
        ("Kalman on encoder", lambda: kalman_encoder(chain, dt, form="current", noise=noise)),
        ("Kalman on encoder + disturbance", lambda: kalman_disturbance(chain)),
    ]
    entries: list[tuple[str, Callable[[], Estimator]]] = [(name, functools.partial(_designed, name, make)) for name, make in makers]
    if identify is not None:
        identified = functools.partial(IdentifiedEstimator, nominal=chain, identify=identify)
        entries.insert(6, ("identified + ARSO lag/Kalman", functools.partial(identified, "identified + ARSO lag/Kalman", design=kalman_lag)))
        # The fair counterpart: the best encoder filter on the same identified model.
        name = "identified + Kalman on encoder + disturbance"
        entries.append((name, functools.partial(identified, name, design=kalman_disturbance)))
    names = [name for name, _ in entries]
    wanted = names if include is None else list(include)
    unknown = [w for w in wanted if w not in names]
    if unknown:
        raise ValueError(f"unknown estimator names {unknown}; choose from {names}")
    return [make() for name, make in entries if name in wanted]


#: Scenario names of :func:`scenario_suite`, in table order.
SCENARIOS = ("nominal", "mismatch", "friction", "noise", "offset", "combined")


#: The set-up the scenario levels were first set on (the paper's Table I): its total moving
#: mass (actuator and three 0.019 kg masses), kg, and force constant, N/A.
REFERENCE_MOVING_MASS = 0.059 + 3 * 0.019
REFERENCE_FORCE_CONSTANT = 6.43


def scenario_levels(chain: MassSpringChain | None = None) -> dict[str, dict[str, Any]]:
    """Scenario changes of :func:`scenario_suite`, set relative to a set-up.

    On the reference set-up (the paper's, and whenever ``chain`` is None) the levels are:
    mismatch ±10 % on every parameter; viscous friction 0.5 N s/m and Coulomb friction
    0.05 N on the actuator; 10 mA rms current noise; a 2 mm initial offset of the masses.
    For another ``chain`` they keep their effect on the motion: the mismatch and the
    offset stay as they are (already relative, and in the motion's own units), the
    friction forces scale with the total moving mass ``M`` (the same deceleration for the
    same motion), and the current noise keeps the same force per unit mass
    (``0.01 A * (M / M_ref) * (k_f,ref / k_f)``), with ``M_ref =``
    :data:`REFERENCE_MOVING_MASS` and ``k_f,ref =`` :data:`REFERENCE_FORCE_CONSTANT`.

    Parameters
    ----------
    chain : MassSpringChain, optional
        The set-up (default: the reference levels).

    Returns
    -------
    dict of str to dict
        ``{scenario name: {Scenario field: value}}`` in :data:`SCENARIOS` order.

    Raises
    ------
    TypeError
        If ``chain`` is not a :class:`~arso.models.MassSpringChain`.

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> heavy = MassSpringChain(0.118, 6.43, [0.038] * 3, [600.0] * 3, [0.2] * 3)
    >>> scenario_levels(heavy)["friction"]
    {'viscous_friction': 1.0, 'coulomb_friction': 0.1}
    """
    mass_ratio, force_ratio = 1.0, 1.0
    if chain is not None:
        if not isinstance(chain, MassSpringChain):
            raise TypeError(f"chain must be a MassSpringChain, got {type(chain).__name__}")
        mass_ratio = (chain.actuator_mass + sum(chain.masses)) / REFERENCE_MOVING_MASS
        force_ratio = REFERENCE_FORCE_CONSTANT / chain.force_constant
    viscous, coulomb = 0.5 * mass_ratio, 0.05 * mass_ratio
    noise = 0.01 * mass_ratio * force_ratio
    # Rounded to 12 decimals, so that the reference set-up gets exactly its own levels.
    friction = {"viscous_friction": round(viscous, 12), "coulomb_friction": round(coulomb, 12)}
    return {
        "nominal": {},
        "mismatch": {"mismatch": 0.1},
        "friction": friction,
        "noise": {"current_noise": round(noise, 12)},
        "offset": {"initial_offset": 0.002},
        "combined": {"mismatch": 0.1, **friction, "current_noise": round(noise, 12), "initial_offset": 0.002},
    }


def scenario_suite(base: Scenario | None = None, seeds: Sequence[int] = (0, 1, 2), names: Iterable[str] | None = None,
                   chain: MassSpringChain | None = None) -> list[Scenario]:
    """The comparison scenarios, each with several seeds.

    ``nominal``: the base scenario. ``mismatch``: every physical parameter off by up to
    ±10% (uniform, seeded). ``friction``: unmodelled viscous and Coulomb friction on the
    actuator. ``noise``: white noise on the applied current (on the reference set-up, the
    10 mA the Kalman designs assume by default). ``offset``: the masses start displaced (up
    to 2 mm) while the estimators start at rest. ``combined``: all of these at once. The
    levels are set relative to ``chain`` (:func:`scenario_levels`); run them at the
    set-up's own sample time with ``base=Scenario(sample_time=...)``.

    Parameters
    ----------
    base : Scenario, optional
        Motion, duration, sample time and sensors shared by all (default :class:`Scenario`).
    seeds : sequence of int, optional
        One run per seed per scenario.
    names : iterable of str, optional
        Only these scenarios (see ``SCENARIOS``).
    chain : MassSpringChain, optional
        The set-up the friction and noise levels are relative to (default: the reference
        set-up's levels).

    Returns
    -------
    list of Scenario

    Raises
    ------
    ValueError
        If a name is unknown, or ``base`` has a departure (mismatch, friction, noise,
        offset) of its own.
    """
    base = base if base is not None else Scenario()
    if describe(base) != NOMINAL:
        # Each scenario is named for what it adds to the base; a departure in the base would go unnamed.
        raise ValueError(f"base departs from the nominal experiment ({describe(base)}); give it only the motion, "
                         f"duration, sample time and sensors, and choose the departures by name")
    changes = scenario_levels(chain)
    selected = list(SCENARIOS) if names is None else list(names)
    unknown = [n for n in selected if n not in changes]
    if unknown:
        raise ValueError(f"unknown scenarios {unknown}; choose from {list(SCENARIOS)}")
    return [base.with_(name=n, seed=s, **changes[n]) for n in selected for s in seeds]


@dataclass(frozen=True)
class ComparisonRow:
    """One estimator on one scenario run.

    Parameters
    ----------
    method, scenario : str
        Names.
    seed : int
        Scenario seed.
    worst_position_pct : float
        Largest position error after ``t_eval``, % of peak-to-peak.
    worst_velocity_pct : float
        Largest velocity error after ``t_eval``, % of peak-to-peak.
    rms_position_pct : float
        Largest RMS position error after ``t_eval``, % of peak-to-peak.
    convergence_time : float
        Time to enter and stay in the convergence band, s.
    """

    method: str
    scenario: str
    seed: int
    worst_position_pct: float
    worst_velocity_pct: float
    rms_position_pct: float
    convergence_time: float


@dataclass(frozen=True)
class Comparison:
    """All rows of a comparison, with the per-run results kept for plotting.

    Parameters
    ----------
    rows : tuple of ComparisonRow
        One per (method, scenario, seed).
    results : tuple of SimulationResult
        One per scenario run.
    """

    rows: tuple[ComparisonRow, ...]
    results: tuple[SimulationResult, ...] = field(repr=False, default=())

    @property
    def methods(self) -> list[str]:
        """Method names in first-seen order."""
        return list(dict.fromkeys(r.method for r in self.rows))

    @property
    def scenarios(self) -> list[str]:
        """Scenario names in first-seen order."""
        return list(dict.fromkeys(r.scenario for r in self.rows))

    def summary(self) -> dict[tuple[str, str], tuple[float, float]]:
        """Per (method, scenario): the worst position error over seeds (%) and the worst convergence time (s).

        Returns
        -------
        dict
            ``{(method, scenario): (worst_position_pct, convergence_time)}``.
        """
        out: dict[tuple[str, str], tuple[float, float]] = {}
        for r in self.rows:
            key = (r.method, r.scenario)
            pos, conv = out.get(key, (-math.inf, -math.inf))
            out[key] = (max(pos, r.worst_position_pct), max(conv, r.convergence_time))
        return out

    def to_markdown(self) -> str:
        """The method × scenario table: worst position error % p2p / convergence time (s).

        Returns
        -------
        str
            A Markdown table.
        """
        s = self.summary()
        head = "| method | " + " | ".join(self.scenarios) + " |"
        rule = "|---|" + "---|" * len(self.scenarios)
        lines = [head, rule]
        for m in self.methods:
            cells = [_cell(*s[(m, sc)]) for sc in self.scenarios]
            lines.append(f"| {m} | " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def to_csv(self) -> str:
        """Every row as CSV (one line per method, scenario and seed).

        Returns
        -------
        str
        """
        buf = io.StringIO()
        writer = csv.writer(buf)
        names = [f.name for f in dataclasses.fields(ComparisonRow)]
        writer.writerow(names)
        for r in self.rows:
            writer.writerow([getattr(r, n) for n in names])
        return buf.getvalue()


def _cell(pos: float, conv: float) -> str:
    if not math.isfinite(pos) or pos > 1e4:
        return "diverges"
    c = "never" if not math.isfinite(conv) else f"{conv:.2f} s"
    return f"{pos:.2f}% / {c}"


_RUNS: dict[str, Any] = {}


def _share_runs(chain: MassSpringChain, methods: Sequence[Estimator], scenarios: Sequence[Scenario],
                loop: PositionLoop | None, t_eval: float, band: float) -> None:
    _RUNS.update(chain=chain, methods=methods, scenarios=scenarios, loop=loop, t_eval=t_eval, band=band)


def _run_scenario(index: int) -> SimulationResult:
    """One scenario run; its record's scenario is left out (its reference functions do not pickle)."""
    r = _RUNS
    res = simulate(r["chain"], r["methods"], r["scenarios"][index], r["loop"], r["t_eval"], r["band"])
    return dataclasses.replace(res, record=dataclasses.replace(res.record, scenario=None))  # type: ignore[arg-type]


def compare(
    chain: MassSpringChain,
    scenarios: Sequence[Scenario],
    methods: Sequence[Estimator],
    *,
    loop: PositionLoop | None = None,
    t_eval: float = 0.5,
    band: float = 5.0,
    progress: bool = False,
    on_run: Callable[[], None] | None = None,
    jobs: int | None = None,
) -> Comparison:
    """Runs every method on every scenario.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal set-up.
    scenarios : sequence of Scenario
        The runs (see :func:`scenario_suite`).
    methods : sequence of Estimator
        The estimators (see :func:`estimators`).
    loop : PositionLoop, optional
        Position controller.
    t_eval : float, optional
        Start of the error window, s.
    band : float, optional
        Convergence band, % of peak-to-peak.
    progress : bool, optional
        Show a progress bar (tqdm) on standard error.
    on_run : callable, optional
        Called after each scenario run (for a caller's own progress display).
    jobs : int, optional
        Worker processes over the scenario runs (default: the number of cores,
        :func:`arso.parallel.default_jobs`). Every run carries its own seed, so the
        result is the same, bit for bit, for any ``jobs``.

    Returns
    -------
    Comparison
    """
    check_jobs(jobs)
    # The identifications first, each once (the runs in the workers then find them cached).
    pending = pending_identifications(chain, scenarios, methods)
    if pending:
        import scipy.signal  # noqa: F401  (the fits filter with it: imported once, before the workers fork)
    store_identifications(zip([key for key, _ in pending], parallel_calls([call for _, call in pending], jobs)))
    runs = parallel_map(_run_scenario, range(len(scenarios)), jobs, initializer=_share_runs,
                        initargs=(chain, methods, scenarios, loop, t_eval, band))
    if progress:
        from tqdm import tqdm

        runs = iter(tqdm(runs, total=len(scenarios), desc="scenarios", unit="run"))
    rows: list[ComparisonRow] = []
    results: list[SimulationResult] = []
    for sc, run in zip(scenarios, runs):
        # The scenario went out as an index: put the caller's own object back.
        res = dataclasses.replace(run, record=dataclasses.replace(run.record, scenario=sc))
        results.append(res)
        if on_run is not None:
            on_run()
        for name, m in res.metrics.items():
            rows.append(ComparisonRow(name, sc.name, sc.seed, m.worst_position_pct, float(np.max(m.max_error_pct[1::2])),
                                      float(np.max(m.rms_error_pct[0::2])), m.convergence_time))
    _RUNS.clear()
    return Comparison(tuple(rows), tuple(results))
