"""Figures (arso.plotting, arso.plot_robustness) checked through matplotlib's artist tree.

Each figure must have labelled axes with units, the legend entries a reader needs, and, on
the error panels, the convergence band at the metrics' band and a log scale; the title of
Fig. 4 must state the convergence time the metrics computed. Short runs keep this fast.
"""

from __future__ import annotations

import math
import re

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402

from arso.compare import compare, estimators, scenario_suite  # noqa: E402
from arso.designs import DOBParams  # noqa: E402
from arso.paper import BEST_ARSO, paper_chain  # noqa: E402
from arso.plot_robustness import plot_eigenvalue_cloud, plot_histogram  # noqa: E402
from arso.plotting import plot_estimates, plot_experiments, plot_reaction_force, plot_summary  # noqa: E402
from arso.robustness import relative_intervals, robustness  # noqa: E402
from arso.simulate import Scenario, simulate  # noqa: E402

CHAIN = paper_chain()
UNIT = re.compile(r"\((mm|mm/s|mA|s|N|% of p2p|-|rad/s|1/s|fraction, -|% of peak-to-peak)\)$")


@pytest.fixture(scope="module")
def run():
    return simulate(CHAIN, estimators(CHAIN, include=[BEST_ARSO]), Scenario(duration=0.8))


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def assert_units(ax, x: bool = True, y: bool = True) -> None:
    """Quantities are labelled with a unit in parentheses (a count needs none)."""
    for label in [ax.get_xlabel()] * x + [ax.get_ylabel()] * y:
        assert UNIT.search(label) or label == "number of cases", f"axis label without a unit: {label!r}"


def legend_texts(owner) -> list[str]:
    legends = owner.legends if hasattr(owner, "legends") and not hasattr(owner, "get_legend") else [owner.get_legend()]
    return [t.get_text() for leg in legends if leg is not None for t in leg.get_texts()]


def band_lines(ax, band: float) -> list:
    return [ln for ln in ax.get_lines() if np.allclose(ln.get_ydata(), band) and len(set(ln.get_xdata())) == 2]


def draw(figure: str, run):
    """One of the paper's figures by name, from short runs."""
    if figure == "summary":
        methods = estimators(CHAIN, include=["open-loop model", BEST_ARSO])
        return plot_summary(compare(CHAIN, scenario_suite(Scenario(duration=0.6), seeds=(0,), names=("nominal",)), methods))
    if figure == "reaction_force_lag":
        design = estimators(CHAIN, include=[BEST_ARSO])[0].design
        return plot_reaction_force(run, BEST_ARSO, design.dob, design.rfob)
    return {"fig4": lambda: plot_estimates(run, BEST_ARSO), "fig5": lambda: plot_experiments([("a", run)], BEST_ARSO),
            "fig5_two_rows": lambda: plot_experiments([("a", run), ("b", run)], BEST_ARSO),
            "reaction_force": lambda: plot_reaction_force(run, BEST_ARSO)}[figure]()


def test_fig4_error_panel_log_scale_band_and_title(run) -> None:
    m = run.metrics[BEST_ARSO]
    fig = plot_estimates(run, BEST_ARSO)
    axes = fig.axes
    assert len(axes) == 6
    for ax in axes:
        assert_units(ax)
    err = axes[5]
    assert err.get_yscale() == "log"
    assert len(band_lines(err, m.band)) == 1
    labels = legend_texts(err)
    assert f"{m.band:g} % convergence band" in labels
    assert {"x1 error", "x2 error", "x3 error"} <= set(labels)
    assert f"converged at {m.convergence_time:.3f} s" in labels
    # The title states the same convergence time and band as the metrics.
    assert math.isfinite(m.convergence_time)
    assert f"within {m.band:g} % of peak-to-peak from {m.convergence_time:.3f} s" in fig._suptitle.get_text()
    # The plotted errors are the metrics' normalisation: their maximum after t_eval is the worst error.
    t = run.t
    worst = max(float(np.max(ln.get_ydata()[t >= m.t_eval])) for ln in err.get_lines() if "error" in ln.get_label())
    assert worst == pytest.approx(m.worst_position_pct, rel=1e-9)
    assert {"actual", "estimated"} <= set(legend_texts(fig))


def test_fig5_has_error_panels_and_legends_outside_the_axes(run) -> None:
    fig = plot_experiments([("first", run), ("second", run)], BEST_ARSO)
    axes = np.array(fig.axes).reshape(2, 4)
    for ax in axes.flat:
        assert_units(ax)
        assert ax.get_legend() is None, "legends inside the panels cover the data"
    band = run.metrics[BEST_ARSO].band
    for ax in axes[:, 3]:
        assert ax.get_yscale() == "log"
        assert len(band_lines(ax, band)) == 1
    labels = legend_texts(fig)
    assert {"actual", "estimated", "x1 error", "x3 error", f"{band:g} % convergence band"} <= set(labels)


def test_fig5_legend_keys_the_convergence_line_and_the_evaluation_window(run) -> None:
    fig = plot_experiments([("first", run), ("second", run)], BEST_ARSO)
    m = run.metrics[BEST_ARSO]
    (legend,) = fig.legends
    keys = dict(zip((t.get_text() for t in legend.get_texts()), legend.legend_handles))
    # Each error panel draws a convergence line and a grey window: the legend keys both, in their style.
    err = fig.axes[3]
    (line,) = [ln for ln in err.get_lines() if ln.get_label().startswith("converged")]
    (window,) = [p for p in err.patches if p.get_label().startswith("t ≥")]
    conv = keys["convergence time (in the title)"]
    assert (conv.get_color(), conv.get_linestyle()) == (line.get_color(), line.get_linestyle())
    win = keys[f"t ≥ {m.t_eval:g} s: where the worst error (in the title) is measured"]
    assert tuple(win.get_facecolor()) == pytest.approx(tuple(window.get_facecolor()))


def test_reaction_force_shows_truth_estimate_and_modelled_lag(run) -> None:
    design = estimators(CHAIN, include=[BEST_ARSO])[0].design
    fig = plot_reaction_force(run, BEST_ARSO, design.dob, design.rfob)
    top, bottom = fig.axes
    assert_units(top, x=False)  # shares the time axis of the panel below
    assert_units(bottom)
    lines = {ln.get_label(): ln for ln in top.get_lines()}
    truth = lines[r"actual $f_\mathrm{reac}$"].get_ydata()
    estimate = lines[rf"estimate $\hat{{f}}_\mathrm{{reac}}$ ({BEST_ARSO})"].get_ydata()
    lagged = lines[r"actual $f_\mathrm{reac}$ through the modelled DOB + RFOB lag"].get_ydata()
    np.testing.assert_array_equal(truth, run.record.f_reac)
    np.testing.assert_array_equal(estimate, run.estimates[BEST_ARSO].reaction_force)
    # The modelled lag explains most of the estimation error (the rest: friction, noise).
    late = run.t >= 0.2
    assert np.std((estimate - lagged)[late]) < 0.5 * np.std((estimate - truth)[late])
    assert len(legend_texts(bottom)) == 3
    # The lag lies on the estimate: it is drawn wider and beneath it, in both panels, so both show.
    for ax, (est_label, lag_label) in ((top, (rf"estimate $\hat{{f}}_\mathrm{{reac}}$ ({BEST_ARSO})",
                                              r"actual $f_\mathrm{reac}$ through the modelled DOB + RFOB lag")),
                                       (bottom, (r"$\hat{f}_\mathrm{reac}$ − $f_\mathrm{reac}$", r"modelled lag − $f_\mathrm{reac}$"))):
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        est, lag = lines[est_label], lines[lag_label]
        assert lag.get_linewidth() >= 2.5 * est.get_linewidth() and lag.get_zorder() < est.get_zorder()


def test_reaction_force_needs_a_reaction_force_estimate(run) -> None:
    encoder = simulate(CHAIN, estimators(CHAIN, include=["Kalman on encoder"]), Scenario(duration=0.6))
    with pytest.raises(ValueError, match="has no reaction-force estimate"):
        plot_reaction_force(encoder, "Kalman on encoder", DOBParams(0.059, 6.43))


def test_a_method_that_was_not_run_is_named_with_the_ones_that_were(run) -> None:
    # A bare KeyError('ARSO') used to come from deep inside the figure code.
    for plot in (lambda: plot_estimates(run, "ARSO"), lambda: plot_reaction_force(run, "ARSO")):
        with pytest.raises(KeyError, match=rf"method 'ARSO' was not run \(the result has '{BEST_ARSO}'\)"):
            plot()
    with pytest.raises(KeyError, match=rf"method 'ARSO' was not run in 'short' \(the result has '{BEST_ARSO}'\)"):
        plot_experiments([("short", run)], "ARSO")


def test_summary_legend_outside_no_cap_text_and_time_in_labels() -> None:
    methods = estimators(CHAIN, include=["open-loop model", BEST_ARSO, "Kalman on encoder"])
    c = compare(CHAIN, scenario_suite(Scenario(duration=0.6), seeds=(0,), names=("nominal", "mismatch")), methods)
    fig = plot_summary(c)
    ax = fig.axes[0]
    assert ax.get_legend() is None
    labels = legend_texts(fig)
    assert {m.name for m in methods} <= set(labels)
    assert "after 0.5 s" in ax.get_ylabel() and "capped" not in ax.get_title()
    assert_units(ax, x=False)  # the x axis holds the scenario names
    colours = {tuple(np.round(p.get_facecolor(), 3)) for p in ax.patches}
    assert len(colours) == 3


@pytest.mark.parametrize("figure", ["fig4", "fig5", "reaction_force", "summary"])
def test_titles_where_automatic_placement_would_leave_them(run, figure) -> None:
    # The titles sit at the panels' top edge instead of being placed on each draw. That
    # placement moves a title only when the x axis's ticks or label reach above its bottom,
    # or when the y axis's offset text overlaps it; neither may happen here.
    fig = draw(figure, run)
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    titled = [ax for ax in fig.axes if ax.get_title()]
    assert titled
    for ax in titled:
        assert ax.title.get_position()[1] == 1.0
        above = ax.xaxis.get_ticks_position() in ("top", "unknown") or ax.xaxis.get_label_position() == "top"
        box = ax.xaxis.get_tightbbox(renderer) if above else None
        reach = (box if box is not None else ax.get_window_extent(renderer)).ymax
        assert ax.title.get_window_extent(renderer).ymin >= reach
        offset = ax.yaxis.offsetText
        if offset.get_visible() and offset.get_text():
            assert not offset.get_window_extent(renderer).overlaps(ax.title.get_window_extent(renderer))


def test_histogram_formats_like_the_cli() -> None:
    design = estimators(CHAIN, include=[BEST_ARSO])[0].design
    two = dict(list(relative_intervals(CHAIN, 0.05).items())[:2])  # 4 vertices: fast
    res = robustness(design, two, nominal=CHAIN, samples=8, seed=1)
    fig = plot_histogram(res, "error_gain")
    ax = fig.axes[0]
    assert_units(ax)
    labels = legend_texts(ax)
    assert f"nominal {res.nominal_error_gain:.4f}" in labels
    assert f"worst {res.worst_error_gain:.4f}" in labels
    assert "%" not in ax.get_xlabel()
    cloud = plot_eigenvalue_cloud(res)
    ax = cloud.axes[0]
    assert_units(ax)
    x0, x1 = ax.get_xlim()
    assert 0.0 < x0 < 1.0 < x1 < 1.1, "zoomed to the slow eigenvalues around z = 1, not the whole circle"
    hidden = re.search(r"zoomed to the slow ones, (\d+) of (\d+) outside\)$", ax.get_title())
    assert hidden and int(hidden[2]) == res.eigenvalues.size + res.nominal_eigenvalues.size
    assert {"nominal", "unit circle"} <= set(legend_texts(ax))


@pytest.mark.parametrize("figure", ["fig4", "fig5", "reaction_force", "reaction_force_lag", "summary"])
def test_every_label_and_tick_lies_inside_the_figure(run, figure) -> None:
    # Margins are fixed in inches: a tick label wider than they allow (0.15 needs five
    # characters with its minus sign) pushed the reaction-force error's y label off the
    # left edge, where a saved PNG cuts it.
    fig = draw(figure, run)
    if figure.startswith("reaction_force"):  # the lag is named only where it is drawn
        assert fig.axes[1].get_title() == "(b) estimation error" + (" and the modelled lag" if "lag" in figure else "")
    if figure == "summary":  # the paper's 1.2 % line, in the legend, is in view
        assert fig.axes[0].get_ylim()[0] < 1.2 < fig.axes[0].get_ylim()[1]
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    page = fig.bbox
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            box = axis.get_tightbbox(renderer)
            if box is None:
                continue
            assert page.x0 - 0.5 <= box.x0 and box.x1 <= page.x1 + 0.5 and page.y0 - 0.5 <= box.y0, \
                f"{figure}: {axis.get_label_text()!r} reaches outside the figure ({box} in {page})"


def _boxes_a_legend_must_not_cover(fig, legend, renderer) -> list:
    """The axes' tick labels and axis labels, and every plot area but the legend's own
    when the legend sits inside it (a loc="upper right" legend in its panel)."""
    own = legend.axes if legend in [ax.get_legend() for ax in fig.axes] else None
    box = legend.get_window_extent(renderer)
    boxes = []
    for ax in fig.axes:
        boxes += [b for b in (ax.xaxis.get_tightbbox(renderer), ax.yaxis.get_tightbbox(renderer)) if b is not None]
        area = ax.get_window_extent(renderer)
        inside = ax is own and area.x0 <= box.x0 and box.x1 <= area.x1 and area.y0 <= box.y0 and box.y1 <= area.y1
        if not inside:
            boxes.append(area)
    return boxes


@pytest.mark.parametrize("figure", ["fig4", "fig5", "fig5_two_rows", "reaction_force_lag", "summary"])
def test_legends_cover_no_panel_and_no_label(run, figure) -> None:
    # A legend outside the panels must leave the panels, their ticks and axis labels free:
    # fig5's two-row legend once covered the bottom row's "time (s)".
    fig = draw(figure, run)
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends
    for legend in legends:
        box = legend.get_window_extent(renderer).shrunk(0.999, 0.999)
        others = [o.get_window_extent(renderer) for o in legends if o is not legend]
        for other in _boxes_a_legend_must_not_cover(fig, legend, renderer) + others:
            assert not box.overlaps(other), f"{figure}: legend {[t.get_text() for t in legend.get_texts()][:2]} covers {other}"


@pytest.fixture(scope="module")
def study():
    from arso.vibration import vibration_study

    return vibration_study(CHAIN, estimators(CHAIN, include=[BEST_ARSO])[0].design, duration=0.4, mismatch_set=1)


def test_control_figure_names_the_scenario_inside_the_figure(study) -> None:
    from arso.vibration import plot_moves

    fig = plot_moves(study, "friction")
    top, bottom = fig.axes
    assert_units(top, x=False)  # shares the time axis of the panel below
    assert_units(bottom)
    title = top.get_title()
    assert title.startswith("Point-to-point move of the last mass: friction")
    assert "viscous friction 0.5 N s/m, Coulomb friction 0.05 N" in title
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    box, page = top.title.get_window_extent(renderer), fig.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1 and box.y1 <= page.y1, f"title cut off: {box} in {page}"
    assert top.get_legend() is not None and bottom.get_legend() is None


def test_an_estimator_keeps_its_family_colour_from_the_comparison_to_the_control_figure(study) -> None:
    from arso.vibration import plot_moves

    lines = {ln.get_label(): ln for ln in plot_moves(study, "nominal").axes[0].get_lines()}
    methods = estimators(CHAIN, include=["open-loop model", BEST_ARSO, "Kalman on encoder"])
    summary = plot_summary(compare(CHAIN, scenario_suite(Scenario(duration=0.6), seeds=(0,), names=("nominal",)), methods))
    bars = {c.get_label(): c.patches[0].get_facecolor() for c in summary.axes[0].containers}
    kalman = matplotlib.colors.to_rgba(lines["SF on Kalman"].get_color())
    assert kalman == pytest.approx(bars["Kalman on encoder"])
    # The ARSO feedbacks take colours of the summary's ARSO family (viridis), none of the Kalman's (Oranges).
    def nearest(colour, cmap: str) -> float:
        shades = matplotlib.colormaps[cmap](np.linspace(0.0, 1.0, 1001))[:, :3]
        return float(np.min(np.linalg.norm(shades - np.asarray(matplotlib.colors.to_rgb(colour)), axis=1)))

    for colour in [lines["SF on ARSO"].get_color(), lines["SF + I on ARSO"].get_color(), bars[BEST_ARSO]]:
        assert nearest(colour, "viridis") < 1e-2 < nearest(colour, "Oranges"), colour
    assert nearest(kalman, "Oranges") < 1e-2
    # The feedback on the true state is drawn as the truth is in Fig. 4 and 5: black.
    assert matplotlib.colors.to_hex(lines["SF on true state"].get_color()) == "#000000"


def test_standard_methods_are_the_comparisons_names_in_table_order() -> None:
    from arso.paper import identified_chain
    from arso.plotting import STANDARD_METHODS

    assert tuple(e.name for e in estimators(CHAIN, identify=identified_chain)) == STANDARD_METHODS


@pytest.mark.parametrize("figure", ["fig4", "fig5", "reaction_force_lag"])
def test_the_estimate_is_drawn_in_its_bar_colour_of_the_summary_and_dashed(run, figure) -> None:
    # Fig. 4 and 5 drew every estimate red: the estimator's colour must be its bar's in the
    # summary (a subset of the comparison here, so the shade may not depend on which others
    # are compared), and the line style must tell it from the black truth in grey-scale print.
    methods = estimators(CHAIN, include=["open-loop model", "ARSO discrete (foh)", BEST_ARSO, "Kalman on encoder"])
    summary = plot_summary(compare(CHAIN, scenario_suite(Scenario(duration=0.6), seeds=(0,), names=("nominal",)), methods))
    bars = {c.get_label(): c.patches[0].get_facecolor() for c in summary.axes[0].containers}
    fig = draw(figure, run)
    label = rf"estimate $\hat{{f}}_\mathrm{{reac}}$ ({BEST_ARSO})" if figure.startswith("reaction") else "estimated"
    estimates = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_label() == label]
    truths = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_label() in ("actual", r"actual $f_\mathrm{reac}$")]
    assert estimates and truths
    for line in estimates:
        assert matplotlib.colors.to_rgba(line.get_color()) == pytest.approx(bars[BEST_ARSO])
        assert line.get_linestyle() == "--"
    for line in truths:
        assert matplotlib.colors.to_hex(line.get_color()) == "#000000" and line.get_linestyle() == "-"
    # No estimate in the figure keeps the old red.
    red = matplotlib.colors.to_rgba("tab:red")
    assert all(matplotlib.colors.to_rgba(ln.get_color()) != red for ax in fig.axes for ln in ax.get_lines())


def test_robustness_titles_say_the_spread_and_fit_in_the_figure() -> None:
    design = estimators(CHAIN, include=[BEST_ARSO])[0].design
    two = dict(list(relative_intervals(CHAIN, 0.05).items())[:2])
    res = robustness(design, two, nominal=CHAIN, samples=8, seed=1)
    for fig in (plot_histogram(res, "error_gain"), plot_eigenvalue_cloud(res)):
        ax = fig.axes[0]
        assert "2 parameters within ±5 %" in ax.get_title()
        assert f"({res.radius.size} cases" in ax.get_title()
        renderer = FigureCanvasAgg(fig).get_renderer()  # made without pyplot: no canvas of its own
        fig.draw(renderer)
        box, page = ax.title.get_window_extent(renderer), fig.bbox
        assert page.x0 <= box.x0 and box.x1 <= page.x1 and box.y1 <= page.y1, f"title cut off: {box} in {page}"
    # All eleven parameters at ±10 %, the `arso robustness` default, make the longest titles.
    res = robustness(design, relative_intervals(CHAIN, 0.1), nominal=CHAIN, samples=0, seed=1)
    for fig in (plot_histogram(res, "error_gain"), plot_eigenvalue_cloud(res)):
        ax = fig.axes[0]
        assert "11 parameters within ±10 %" in ax.get_title()
        renderer = FigureCanvasAgg(fig).get_renderer()  # made without pyplot: no canvas of its own
        fig.draw(renderer)
        box, page = ax.title.get_window_extent(renderer), fig.bbox
        assert page.x0 <= box.x0 and box.x1 <= page.x1, f"title cut off: {box} in {page}"


def _rig_estimate(rejected: int = 3):
    """A two-mass log's estimate whose last samples reach the panels' corners (where a legend inside went)."""
    from arso.commission import Estimate

    t = np.arange(0.0, 1.5, 5e-4)
    swing = np.sin(2 * np.pi * 1.3 * t) * (1.0 + 4.0 * (t > 1.4))
    states = np.column_stack([3e-3 * swing, 0.1 * swing, 3.2e-3 * swing, 0.12 * swing])
    status = np.zeros(t.size, dtype=np.uint8)
    status[100:100 + rejected] = 3
    return Estimate(t, states, 0.2 * swing, status, ("x1", "v1", "x2", "v2"), np.zeros((t.size, 0)), ())


@pytest.mark.parametrize("figure", ["estimate", "validation", "validation_after"])
def test_rig_figures_units_titles_and_legends_beside_the_data(figure) -> None:
    from arso.commission import Validation
    from arso.rig_plots import plot_estimate, plot_validation

    est = _rig_estimate()
    if figure == "estimate":
        fig = plot_estimate(est)
        assert [ax.get_ylabel() for ax in fig.axes] == ["position (mm)", "velocity (mm/s)", "reaction force (N)"]
        assert fig.axes[0].get_title() == "Estimates from the log (3 rejected samples)"
        assert legend_texts(fig.axes[2]) == [r"$\hat{f}_\mathrm{reac}$", "rejected sample"]
        # The velocities are drawn in mm/s, as the label says.
        np.testing.assert_allclose(fig.axes[1].get_lines()[0].get_ydata(), 1e3 * est.states[:, 1])
    else:
        after = 1.0 if figure == "validation_after" else None
        ref = est.states[:, 2] + 1e-6
        v = Validation(est, {"laser2": ("x2", ref)}, {"laser2": est.states[:, 2] - ref}, {"laser2": 0.03},
                       {"laser2": 0.0}, after)
        fig = plot_validation(v)
        window = "after 1 s" if after else "after convergence"
        assert fig.axes[0].get_title() == f"Validation against reference sensors: worst error 0.030 % of peak-to-peak {window}"
    for ax in fig.axes:
        assert_units(ax, x=ax is fig.axes[-1])
    assert_legends_beside(fig)


def assert_legends_beside(fig) -> None:
    """Every panel has a legend, inside the figure, covering no plot area (its own neither)."""
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    page = fig.bbox
    for ax in fig.axes:
        legend = ax.get_legend()
        assert legend is not None
        box = legend.get_window_extent(renderer)
        assert box.x1 <= page.x1 + 0.5, f"legend cut off: {box} in {page}"
        for other in fig.axes:
            assert not box.shrunk(0.999, 0.999).overlaps(other.get_window_extent(renderer))


@pytest.mark.parametrize("worst_pct", [0.03, 40.0])
def test_validation_error_panel_shows_the_error_and_the_band(worst_pct: float) -> None:
    # On a linear axis zoomed to a 0.05 % error, the ±5 % band filled the whole panel.
    from arso.commission import CONVERGENCE_BAND_PCT, Validation
    from arso.rig_plots import plot_validation

    est = _rig_estimate()
    ref = est.states[:, 2]
    span = float(np.ptp(ref))
    error = 0.01 * worst_pct * span * np.sin(2 * np.pi * 7.0 * est.t)
    error[:5] = 0.0  # an exact zero has no logarithm
    v = Validation(est, {"laser2": ("x2", ref)}, {"laser2": error}, {"laser2": worst_pct}, {"laser2": 0.0}, None)
    ax = plot_validation(v).axes[1]
    assert ax.get_yscale() == "log"
    assert_units(ax)
    (band,) = band_lines(ax, CONVERGENCE_BAND_PCT)
    low, high = np.log10(ax.get_ylim())
    def height(value: float) -> float:  # where a value sits, as a fraction of the panel's height
        return (math.log10(value) - low) / (high - low)
    (drawn,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("x2:")]
    np.testing.assert_allclose(np.max(drawn.get_ydata()), 100.0 * np.max(np.abs(error)) / span)
    assert 0.05 < height(CONVERGENCE_BAND_PCT) < 0.95, "the band is a line inside the panel, not all of it"
    assert 0.1 < height(float(np.max(drawn.get_ydata()))) < 0.95, "the error is shown, not squashed to an edge"
    assert np.all(np.isfinite(drawn.get_ydata()))


@pytest.fixture(scope="module")
def identification():
    """A 2-mass rig identified from a 3 s chirp to 60 Hz (started 20 % off), as ``arso identify`` does."""
    import rigsim
    from arso.excitation import excitation
    from arso.identify_rig import identify_setup
    from arso.models import MassSpringChain
    from arso.rig_log import Log
    from arso.setup_file import Setup

    rig = rigsim.Rig(0.059, 6.43, (0.019, 0.019), (300.0, 300.0), (0.1, 0.1), current_noise=5e-4, sample_time=1e-3)
    start = Setup(1e-3, MassSpringChain(1.2 * 0.059, 6.43, [1.2 * 0.019] * 2, [1.2 * 300.0] * 2, [1.2 * 0.1] * 2), 1e-6)
    ref = excitation(start, duration=3.0, amplitude=2e-3, band=(0.5, 60.0))
    run = rigsim.run(rig, ref.position, seed=1)
    t = np.arange(len(run.x_enc)) * 1e-3
    log = Log("ident.csv", t, run.x_enc, run.i_cmd, {}, 1e-3, 0.0, np.zeros(t.size, dtype=bool))
    return identify_setup(start, log)


def _spans_cover(ax, x: float) -> bool:
    return any(p.get_x() <= x <= p.get_x() + p.get_width() for p in ax.patches)


@pytest.mark.parametrize("figure", ["held_out", "frequency_response"])
def test_identification_report_titles_units_and_legends_beside_the_curves(identification, figure) -> None:
    from arso.rig_plots import plot_frequency_response, plot_held_out

    fig = (plot_held_out if figure == "held_out" else plot_frequency_response)(identification)
    title = fig.axes[0].get_title()
    assert title[0].isupper() and title[1:3].islower(), f"sentence case: {title!r}"
    units = {"held_out": ["(N)", "(N)"], "frequency_response": ["(N/A)", "(deg)", "(dB)"]}[figure]
    for ax, unit in zip(fig.axes, units, strict=True):
        assert ax.get_ylabel().endswith(unit), ax.get_ylabel()
    assert fig.axes[-1].get_xlabel() == ("time (s)" if figure == "held_out" else "frequency (Hz)")
    if figure == "frequency_response":
        # Mathtext, not the raw "|f_reac / i_a|".
        assert fig.axes[0].get_ylabel() == r"$|f_\mathrm{reac} / i_a|$ (N/A)"
        assert fig.axes[1].get_ylabel() == r"$\angle(f_\mathrm{reac} / i_a)$ (deg)"
    assert_legends_beside(fig)  # a lower-left legend sat on the measured curve


def test_frequency_response_shades_where_the_current_does_not_excite_and_the_curves_part(identification) -> None:
    from arso.rig_plots import EXCITED_DB, plot_frequency_response

    fig = plot_frequency_response(identification)
    mag, phase, power = fig.axes
    (level,) = [ln for ln in power.get_lines() if ln.get_label() == "current $i_a$"]
    f, db = level.get_xdata(), level.get_ydata()
    # Every panel shades exactly the frequencies more than EXCITED_DB below the current's peak.
    for ax in fig.axes:
        assert [_spans_cover(ax, x) for x in f] == list(db < -EXCITED_DB)
    assert any(db < -EXCITED_DB) and any(db >= -EXCITED_DB)
    lines = {ln.get_label(): ln for ln in mag.get_lines()}
    measured = lines["measured (scipy.signal.csd / welch)"].get_ydata()
    model = lines["identified model, same estimator"].get_ydata()
    # Where measured and model part by more than a factor 2, the figure says why: it is shaded.
    parted = np.abs(np.log(measured / model)) > np.log(2.0)
    assert parted.any(), "the log's out-of-band part (the drive's loop on encoder noise) is in the figure"
    assert all(_spans_cover(mag, x) for x in f[parted])
    # The phases: the model's unwrapped, the measured within 180 degrees of it (a wrap is no discrepancy).
    lines = {ln.get_label(): ln.get_ydata() for ln in phase.get_lines()}
    model_phase, measured_phase = lines["identified model, same estimator"], lines["measured"]
    assert np.all(np.abs(np.diff(model_phase)) < 180.0)
    assert np.all(np.abs(measured_phase - model_phase) <= 180.0)
    excited = db >= -EXCITED_DB
    assert np.max(np.abs(measured_phase - model_phase)[excited & (f > 3.0)]) < 15.0


def test_summary_fits_the_readme_width_with_its_legend_below() -> None:
    # All six scenarios: the README shows the figure at about 9 in (110 dpi, a 1000 px column);
    # with the legend at the right it was 15.6 in wide and its 8 pt keys shrank to 4 pt.
    methods = estimators(CHAIN, include=["open-loop model", BEST_ARSO, "Kalman on encoder"])
    fig = plot_summary(compare(CHAIN, scenario_suite(Scenario(duration=0.6), seeds=(0,)), methods))
    assert fig.get_size_inches()[0] <= 9.5
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    (legend,) = fig.legends
    box, area = legend.get_window_extent(renderer), fig.axes[0].get_window_extent(renderer)
    assert box.y1 < area.y0 and fig.bbox.y0 <= box.y0, "the legend lies below the bars, inside the figure"


def test_fig5_text_stays_readable_at_readme_width(run) -> None:
    # The README shows Fig. 5 about 9 in wide: at 16 in its 9 pt titles shrank to 5 pt.
    fig = plot_experiments([("a", run), ("b", run)], BEST_ARSO)
    width = fig.get_size_inches()[0]
    assert width <= 14.0
    sizes = [ax.title.get_fontsize() for ax in fig.axes] + [t.get_fontsize() for t in fig.legends[0].get_texts()]
    assert min(sizes) >= 10.0
    assert min(sizes) * 9.0 / width >= 6.4, "text at README width, pt"


def test_fig4_legends_stay_readable_at_readme_width(run) -> None:
    # Fig. 4 is 12 in wide and shown about 9 in wide: its panels' 7 pt legends became 5 pt.
    fig = plot_estimates(run, BEST_ARSO)
    width = fig.get_size_inches()[0]
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == 3
    assert min(t.get_fontsize() for leg in legends for t in leg.get_texts()) * 9.0 / width >= 6.7
