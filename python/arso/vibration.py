"""Point-to-point moves of the last mass: does feeding back the estimate stop the ringing?

Six controllers move the last mass of a chain by ``move`` metres along the same smooth
reference: (a) the actuator's PD loop alone, (b) the PD loop with a ZVD input shaper on the
mode of that loop that rings longest, (c) LQR state feedback on the ARSO estimate, (d) the same law on
an encoder Kalman estimate, (e) the same law on the true state (the bound), (f) LQR state
feedback with integral action on the last mass's estimated position error (anti-windup by
conditional integration) on the ARSO estimate. Each runs in
the exact sampled-data simulator (:func:`arso.simulate.simulate_plant`) under the
scenarios nominal, mismatch, friction and noise.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from arso._common import FloatArray
from arso.feedback_design import EstimateFeedback, StateFeedbackDesign, closed_loop, lqr_design
from arso.kalman_design import kalman_encoder
from arso.models import MassSpringChain
from arso.simulate import PositionLoop, Record, Reference, Scenario, perturb, simulate_plant

__all__ = ["CONTROLLERS", "MoveMetrics", "move_reference", "zvd_shaper", "move_metrics", "vibration_study",
           "format_table", "plot_moves", "vibration_runs"]


#: The controllers compared, in table order.
CONTROLLERS = ("PD", "PD + ZVD", "SF on ARSO", "SF on Kalman", "SF on true state", "SF + I on ARSO")


def move_reference(move: float, duration: float) -> Reference:
    """A smooth move from 0 to ``move`` m over ``duration`` s (raised cosine), then rest.

    Parameters
    ----------
    move : float
        Move length, m.
    duration : float
        Move time, s (positive).

    Returns
    -------
    Reference

    Examples
    --------
    >>> r = move_reference(0.002, 0.1)
    >>> round(float(r.position(np.array([0.05]))[0]), 12), float(r.position(np.array([1.0]))[0])
    (0.001, 0.002)
    """
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive move time in s, got {duration}")
    if not math.isfinite(move):
        raise ValueError(f"move must be a finite length in m, got {move}")

    def position(t: FloatArray) -> FloatArray:
        phase = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
        return move * (0.5 - 0.5 * np.cos(np.pi * phase))

    def velocity(t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        inside = (t >= 0) & (t <= duration)
        return np.where(inside, move * 0.5 * np.pi / duration * np.sin(np.pi * np.clip(t / duration, 0.0, 1.0)), 0.0)

    return Reference(f"move ({1e3 * move:g} mm in {duration:g} s)", position, velocity)


def zvd_shaper(reference: Reference, frequency: float, damping: float) -> Reference:
    """A reference passed through a zero-vibration-derivative shaper for one mode.

    Three impulses ``[1, 2K, K²] / (1 + K)²`` at ``0, T/2, T`` with ``K = exp(−ζπ/√(1 − ζ²))``
    and ``T`` the mode's damped period.

    Parameters
    ----------
    reference : Reference
        The unshaped motion.
    frequency : float
        Undamped natural frequency of the mode, rad/s.
    damping : float
        Its damping ratio, in [0, 1).

    Returns
    -------
    Reference
    """
    if not (math.isfinite(frequency) and frequency > 0):
        raise ValueError(f"frequency must be a positive natural frequency in rad/s, got {frequency}")
    if not (0 <= damping < 1):
        raise ValueError(f"damping must be a damping ratio in [0, 1), got {damping}")
    k = math.exp(-damping * math.pi / math.sqrt(1 - damping**2))
    period = 2 * math.pi / (frequency * math.sqrt(1 - damping**2))
    amplitudes = np.array([1.0, 2 * k, k * k]) / (1 + k) ** 2
    delays = np.array([0.0, period / 2, period])

    def shaped(signal: Any) -> Any:
        return lambda t: sum(a * signal(np.asarray(t, dtype=float) - d) for a, d in zip(amplitudes, delays))

    return Reference(f"{reference.name}, ZVD at {frequency / (2 * np.pi):.3g} Hz", shaped(reference.position),
                     shaped(reference.velocity))


def _first_mode_of_pd(chain: MassSpringChain, loop: PositionLoop) -> tuple[float, float]:
    """Frequency (rad/s) and damping of the oscillatory mode that rings longest (slowest decay) under the PD loop."""
    model = chain.full_model(outputs=("x_a",))
    gain = np.zeros(model.A.shape[0])
    gain[0], gain[1] = loop.kp, loop.kd
    poles = np.linalg.eigvals(model.A - np.outer(model.B[:, 0], gain))
    oscillatory = poles[poles.imag > 1e-6]
    pole = oscillatory[np.argmin(-oscillatory.real)]
    return float(abs(pole)), float(-pole.real / abs(pole))


@dataclass(frozen=True)
class MoveMetrics:
    """How one controller moved the last mass in one scenario.

    Parameters
    ----------
    settling_time : float
        Time from the start of the move after which the last mass stays within ±1 % of the
        move around its target, s (``inf`` if it never does).
    residual_vibration : float
        Largest deviation of the last mass from its target in the last quarter of the run, m.
    peak_current : float
        Largest commanded current, A.
    """

    settling_time: float
    residual_vibration: float
    peak_current: float


def move_metrics(record: Record, move: float) -> MoveMetrics:
    """Settling time, residual vibration and peak current of a move record.

    Parameters
    ----------
    record : Record
        The simulated move.
    move : float
        Move length, m (the target of the last mass).

    Returns
    -------
    MoveMetrics
    """
    last = record.x_true[:, -2]
    error = np.abs(last - move)
    outside = error > 0.01 * abs(move)
    if not outside.any():
        settling = 0.0
    elif outside[-1]:
        settling = math.inf
    else:
        settling = float(record.t[np.flatnonzero(outside)[-1] + 1])
    tail = record.t >= 0.75 * record.t[-1]
    return MoveMetrics(settling, float(np.max(error[tail])), float(np.max(np.abs(record.i_command))))


def _scenarios(chain: MassSpringChain, duration: float, sample_time: float, seed: int) -> dict[str, Scenario]:
    from arso.compare import scenario_levels

    base = Scenario(duration=duration, sample_time=sample_time, fade_in=0.0, seed=seed)
    levels = scenario_levels(chain)
    return {name: base.with_(name=name, **levels[name]) for name in ("nominal", "mismatch", "friction", "noise")}


def vibration_study(chain: MassSpringChain, arso_design: Any, *, move: float = 0.002, move_time: float = 0.15,
                    duration: float = 1.5, sample_time: float = 1e-3, seed: int = 0, mismatch_set: int = 20,
                    feedback: StateFeedbackDesign | None = None,
                    integral_feedback: StateFeedbackDesign | None = None,
                    on_run: Callable[[], None] | None = None) -> dict[str, Any]:
    """Runs the six controllers through the four scenarios and checks robust stability.

    Parameters
    ----------
    chain : MassSpringChain
        The nominal set-up.
    arso_design : ObserverDesign
        The ARSO estimator fed back in (c) (its Coulomb term must be zero).
    move : float, optional
        Move of the last mass, m.
    move_time : float, optional
        Duration of the reference move, s.
    duration : float, optional
        Simulated time, s.
    sample_time : float, optional
        Sample time, s.
    seed : int, optional
        Seed of the mismatch draw and the noise (the numbers are reproducible per seed).
    mismatch_set : int, optional
        Number of ±10 % plants (seeds ``seed .. seed + mismatch_set − 1``) for the
        robust-stability check of the state-feedback loops.
    feedback : StateFeedbackDesign, optional
        The law of (c)-(e) (default ``lqr_design(chain, sample_time, delay=True,
        current_limit=...)`` with the PD loop's current limit).
    integral_feedback : StateFeedbackDesign, optional
        The law of (f) (default: the same with ``integral=True``).
    on_run : callable, optional
        Called with no argument after each simulated run (``len(CONTROLLERS)`` per
        scenario, four scenarios) and after each plant of the robust-stability check
        (``mismatch_set`` of them): :func:`vibration_runs` of them in all. For a progress bar.

    Returns
    -------
    dict
        ``"table"``: rows (controller, scenario, settling_time, residual_vibration,
        peak_current); ``"records"``: the records by (controller, scenario);
        ``"robust"``: per estimate-feedback controller, the fraction of the mismatch set
        whose true closed loop is stable and the largest spectral radius found;
        ``"feedback"`` and ``"integral_feedback"``: the two laws.
    """
    loop = PositionLoop.for_chain(chain)
    fb = feedback if feedback is not None else lqr_design(chain, sample_time, delay=True, current_limit=loop.current_limit)
    fb_i = integral_feedback if integral_feedback is not None else lqr_design(
        chain, sample_time, delay=True, current_limit=loop.current_limit, integral=True)
    kalman = kalman_encoder(chain, sample_time)
    reference = move_reference(move, move_time)
    frequency, damping = _first_mode_of_pd(chain, loop)
    shaped = zvd_shaper(reference, frequency, damping)
    scenarios = _scenarios(chain, duration, sample_time, seed)
    table: list[dict[str, Any]] = []
    records: dict[tuple[str, str], Record] = {}
    for name, scenario in scenarios.items():
        for controller in CONTROLLERS:
            ref = shaped if controller == "PD + ZVD" else reference
            run = scenario.with_(reference=ref)
            if controller.startswith("PD"):
                record = simulate_plant(chain, run, loop)
            else:
                source = {"SF on ARSO": arso_design, "SF on Kalman": kalman, "SF + I on ARSO": arso_design}.get(controller)
                law = EstimateFeedback(fb_i if controller == "SF + I on ARSO" else fb,
                                       source=("true" if source is None else "estimate"), design=source, chain=chain)
                record = simulate_plant(chain, run, controller=law)
            records[(controller, name)] = record
            if on_run is not None:
                on_run()
            m = move_metrics(record, move)
            table.append({"controller": controller, "scenario": name, "settling_time": m.settling_time,
                          "residual_vibration": m.residual_vibration, "peak_current": m.peak_current})
    plants = [perturb(chain, 0.1, np.random.default_rng(seed + j)) for j in range(mismatch_set)]
    robust: dict[str, dict[str, float]] = {}
    laws = (("SF on ARSO", fb, arso_design), ("SF on Kalman", fb, kalman), ("SF + I on ARSO", fb_i, arso_design))
    radii: dict[str, list[float]] = {controller: [] for controller, _, _ in laws}
    for plant in plants:
        for controller, sf, design in laws:
            radii[controller].append(closed_loop(sf, design, chain, plant=plant).spectral_radius)
        if on_run is not None:
            on_run()
    for controller, r in radii.items():
        robust[controller] = {"stable_fraction": float(np.mean(np.array(r) < 1)), "worst_spectral_radius": float(max(r))}
    return {"table": table, "records": records, "robust": robust, "feedback": fb, "integral_feedback": fb_i,
            "shaper": {"frequency_hz": frequency / (2 * math.pi), "damping": damping}}


def vibration_runs(mismatch_set: int = 20) -> int:
    """How often :func:`vibration_study` calls ``on_run``: every controller in the four scenarios, then every plant.

    Examples
    --------
    >>> vibration_runs(20)
    44
    """
    return 4 * len(CONTROLLERS) + mismatch_set


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """The study's table as text: settling time in s, residual vibration in µm, peak current in mA.

    A run that never settles (``settling_time`` infinite) reads "never", as in the comparison table.

    Parameters
    ----------
    rows : sequence of dict
        ``vibration_study(...)["table"]``.

    Returns
    -------
    str

    Examples
    --------
    >>> print(format_table([{"controller": "PD", "scenario": "friction", "settling_time": float("inf"),
    ...                      "residual_vibration": 51.48e-6, "peak_current": 0.0194}]))
    controller        scenario   settling (s)  residual (um)  peak (mA)
    PD                friction          never          51.48       19.4
    """
    lines = [f"{'controller':<18}{'scenario':<10}{'settling (s)':>13}{'residual (um)':>15}{'peak (mA)':>11}"]
    for r in rows:
        settling = f"{r['settling_time']:.3f}" if math.isfinite(r["settling_time"]) else "never"
        lines.append(f"{r['controller']:<18}{r['scenario']:<10}{settling:>13}"
                     f"{1e6 * r['residual_vibration']:>15.2f}{1e3 * r['peak_current']:>11.1f}")
    return "\n".join(lines)


def plot_moves(study: dict[str, Any], scenario: str = "nominal") -> Any:
    """Last-mass position and commanded current of every controller in one scenario.

    Parameters
    ----------
    study : dict
        From :func:`vibration_study`.
    scenario : str, optional
        Which scenario to draw.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    from arso.scenario import describe

    styles = _controller_styles()
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6), layout="constrained")
    for controller in CONTROLLERS:
        record = study["records"][(controller, scenario)]
        style = styles[controller]
        top.plot(record.t, 1e3 * record.x_true[:, -2], label=controller, **style)
        bottom.plot(record.t, 1e3 * record.i_command, label=controller, **{**style, "linewidth": 0.8})
    top.set_ylabel("last mass position (mm)")
    bottom.set_ylabel("commanded current (mA)")
    bottom.set_xlabel("time (s)")
    what = describe(record.scenario)
    # The scenario's description on a line of its own: a long one (friction) ran off the figure.
    top.set_title(f"Point-to-point move of the last mass: {scenario}" + (f"\n({what})" if what != scenario else ""))
    top.legend(loc="lower right", fontsize="small")
    return fig


def _controller_styles() -> dict[str, dict[str, Any]]:
    """A colour per controller; the estimate feedbacks in their estimator's family colour of
    the comparison figures (ARSO blue-green, Kalman orange), the true state black as the
    truth is elsewhere, the PD loops (no estimator) grey."""
    from arso.plotting import family_colour

    return {"PD": {"color": "0.6"}, "PD + ZVD": {"color": "0.3", "linestyle": "--"},
            "SF on ARSO": {"color": family_colour("ARSO", 0.35)},
            "SF on Kalman": {"color": family_colour("Kalman on encoder", 0.0)},
            "SF on true state": {"color": "black"}, "SF + I on ARSO": {"color": family_colour("ARSO", 0.85)}}
