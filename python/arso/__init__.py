"""arso: sensorless state estimation of flexible plants from actuator encoder and current.

The runtime (disturbance observer, reaction force observer, linear observer and the
action-reaction estimator) is compiled Rust, the same code that runs in firmware. Around it:
models and discretisation, observability, pole placement and Kalman design, the paper-form,
discrete and lag-compensated ARSO designs, simulation of the sampled-data loop, the
comparison with encoder Kalman filters, plots and the paper replica.
"""

from importlib.metadata import version as _distribution_version

# The one version number lives in Cargo.toml; maturin writes it into the package metadata.
__version__: str = _distribution_version("arso")

from arso._core import (
    MAX_STATES,
    ActionReactionEstimator,
    DisturbanceObserver,
    LinearObserver,
    ReactionForceObserver,
    status_codes,
)
from arso.models import (
    LinearModel,
    MassSpringChain,
    as_model,
)
from arso.discretize import (
    c2d,
    c2d_hold,
    hold_integrals,
)
from arso.observability import (
    UnobservableMode,
    ObservabilityReport,
    obsv,
    observability,
)
from arso.placement import (
    ObserverPlacement,
    place_observer,
    place,
    match_poles,
)
from arso.designs import (
    DOBParams,
    RFOBParams,
    RuntimeModel,
    ObserverDesign,
    PaperFormDesign,
    runtime_model,
    paper_error_matrix,
    paper_gain_to_state_gain,
    state_gain_to_paper_gain,
    design_paper_form,
    design_arso,
    PAPER_M,
)
from arso.lag import (
    DOBErrorModel,
    dob_error_model,
    lag_model,
    design_lag_compensated,
)
from arso.kalman_design import (
    NoiseModel,
    kalman_gain,
    lqe,
    dlqe,
    kalman_reaction,
    kalman_encoder,
    reaction_noise_variance,
)
from arso.simulate import (
    Reference,
    multisine,
    chirp,
    steps,
    PositionLoop,
    Scenario,
    Record,
    perturb,
    Sample,
    Controller,
    simulate_plant,
    Metrics,
    metrics,
    EstimateTrace,
    Estimator,
    SimulationResult,
    simulate,
)
from arso.compare import (
    PAPER_SLOWEST_POLES,
    SCENARIOS,
    modal_poles,
    paper_poles,
    DesignEstimator,
    IdentifiedEstimator,
    estimators,
    scenario_levels,
    scenario_suite,
    ComparisonRow,
    Comparison,
    compare,
)
from arso.paper import (
    TABLE_I,
    ASSUMED_STIFFNESS,
    ASSUMED_DAMPING,
    TARGET_MAX_ERROR_PCT,
    TARGET_CONVERGENCE_S,
    BEST_ARSO,
    paper_chain,
    paper_m_eigenvalues,
    replica_scenario,
    identified_chain,
    Replica,
    replicate,
)
from arso.identify import (
    IdentificationResult,
    IdentificationValidation,
    chain_parameters,
    identify,
    predicted_reaction_force,
    reaction_force,
    validate_identification,
    with_parameters,
)
from arso.robustness import (
    AugmentedSystem,
    RobustnessResult,
    augmented_system,
    pd_loop,
    relative_intervals,
    robustness,
)
from arso.plot_robustness import plot_eigenvalue_cloud, plot_histogram as plot_robustness_histogram
from arso.export import RuntimeConfig, from_json, to_json, to_rust
from arso.frequency import estimator_system, frequency_response, plot_estimator_bode
from arso.feedback_design import StateFeedbackDesign, lqr_design, ClosedLoop, closed_loop, EstimateFeedback
from arso.export_c import to_c
from arso.plotting import (
    plot_estimates,
    plot_experiments,
    plot_reaction_force,
    plot_summary,
)
from arso.setup_file import LogColumn, LogFormat, Setup
from arso.rig_log import Log, read_log
from arso.excitation import Excitation, excitation
from arso.commission import DesignSummary, Estimate, Validation, design_setup, design_summary, estimate, validate
from arso.identify_rig import RigIdentification, identify_setup

__all__ = [
    "MAX_STATES",
    "ActionReactionEstimator",
    "DisturbanceObserver",
    "LinearObserver",
    "ReactionForceObserver",
    "status_codes",
    "LinearModel",
    "MassSpringChain",
    "as_model",
    "c2d",
    "c2d_hold",
    "hold_integrals",
    "UnobservableMode",
    "ObservabilityReport",
    "obsv",
    "observability",
    "ObserverPlacement",
    "place_observer",
    "place",
    "match_poles",
    "DOBParams",
    "RFOBParams",
    "RuntimeModel",
    "ObserverDesign",
    "PaperFormDesign",
    "runtime_model",
    "paper_error_matrix",
    "paper_gain_to_state_gain",
    "state_gain_to_paper_gain",
    "design_paper_form",
    "design_arso",
    "PAPER_M",
    "DOBErrorModel",
    "dob_error_model",
    "lag_model",
    "design_lag_compensated",
    "NoiseModel",
    "kalman_gain",
    "lqe",
    "dlqe",
    "kalman_reaction",
    "kalman_encoder",
    "reaction_noise_variance",
    "Reference",
    "multisine",
    "chirp",
    "steps",
    "PositionLoop",
    "Scenario",
    "Record",
    "perturb",
    "Sample",
    "Controller",
    "simulate_plant",
    "Metrics",
    "metrics",
    "EstimateTrace",
    "Estimator",
    "SimulationResult",
    "simulate",
    "StateFeedbackDesign",
    "lqr_design",
    "ClosedLoop",
    "closed_loop",
    "EstimateFeedback",
    "PAPER_SLOWEST_POLES",
    "SCENARIOS",
    "modal_poles",
    "paper_poles",
    "DesignEstimator",
    "IdentifiedEstimator",
    "estimators",
    "scenario_levels",
    "scenario_suite",
    "ComparisonRow",
    "Comparison",
    "compare",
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
    "IdentificationResult",
    "IdentificationValidation",
    "chain_parameters",
    "identify",
    "predicted_reaction_force",
    "reaction_force",
    "validate_identification",
    "with_parameters",
    "AugmentedSystem",
    "RobustnessResult",
    "augmented_system",
    "pd_loop",
    "relative_intervals",
    "robustness",
    "plot_eigenvalue_cloud",
    "plot_robustness_histogram",
    "RuntimeConfig",
    "from_json",
    "to_json",
    "to_rust",
    "to_c",
    "estimator_system",
    "frequency_response",
    "plot_estimator_bode",
    "plot_estimates",
    "plot_experiments",
    "plot_reaction_force",
    "plot_summary",
    "LogColumn",
    "LogFormat",
    "Setup",
    "Log",
    "read_log",
    "Excitation",
    "excitation",
    "DesignSummary",
    "Estimate",
    "Validation",
    "design_setup",
    "design_summary",
    "estimate",
    "validate",
    "RigIdentification",
    "identify_setup",
]


def __getattr__(name: str) -> object:
    # The modules renamed after 0.1 (arso.design, .kalman, .plot) stay reachable as attributes
    # for one release; importing them warns. (arso.place is the function above.)
    from arso._deprecated import RENAMED

    if name in RENAMED:
        import importlib

        return importlib.import_module(f"arso.{name}")
    raise AttributeError(f"module 'arso' has no attribute {name!r}")
