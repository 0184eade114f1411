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

# Each module owns its public names (its __all__); the package re-exports them. The
# compiled runtime is listed here, as it cannot carry an __all__ of Python names.
import importlib as _importlib

from arso._core import (
    MAX_STATES,
    ActionReactionEstimator,
    DisturbanceObserver,
    LinearObserver,
    ReactionForceObserver,
    status_codes,
)
from arso.accuracy import *  # noqa: F403
from arso.augmented_loop import *  # noqa: F403
from arso.commission import *  # noqa: F403
from arso.compare import *  # noqa: F403
from arso.controller_interface import *  # noqa: F403
from arso.design_model import *  # noqa: F403
from arso.designs import *  # noqa: F403
from arso.discrete_design import *  # noqa: F403
from arso.discretize import *  # noqa: F403
from arso.export import *  # noqa: F403
from arso.excitation import *  # noqa: F403
from arso.export_c import *  # noqa: F403
from arso.feedback_design import *  # noqa: F403
from arso.frequency import *  # noqa: F403
from arso.identification_validation import *  # noqa: F403
from arso.identify import *  # noqa: F403
from arso.identify_rig import *  # noqa: F403
from arso.kalman_design import *  # noqa: F403
from arso.lag import *  # noqa: F403
from arso.models import *  # noqa: F403
from arso.observability import *  # noqa: F403
from arso.observer_design import *  # noqa: F403
from arso.paper import *  # noqa: F403
from arso.paper_error_dynamics import *  # noqa: F403
from arso.paper_form import *  # noqa: F403
from arso.parameter_intervals import *  # noqa: F403
from arso.parameter_names import *  # noqa: F403
from arso.placement import *  # noqa: F403
from arso.plot_robustness import plot_eigenvalue_cloud
from arso.plot_robustness import plot_histogram as plot_robustness_histogram
from arso.plotting import *  # noqa: F403
from arso.position_loop import *  # noqa: F403
from arso.reference_motion import *  # noqa: F403
from arso.reaction_forces import *  # noqa: F403
from arso.robustness import *  # noqa: F403
from arso.robustness_result import *  # noqa: F403
from arso.rig_log import *  # noqa: F403
from arso.runtime import *  # noqa: F403
from arso.scenario import *  # noqa: F403
from arso.setup_file import *  # noqa: F403
from arso.simulate import *  # noqa: F403

_CORE = ["MAX_STATES", "ActionReactionEstimator", "DisturbanceObserver", "LinearObserver", "ReactionForceObserver",
         "status_codes"]
# In order of the layers (design_model, paper_error_dynamics, observer_design,
# discrete_design and paper_form: their names come through designs' __all__). Looked up
# in sys.modules: several package attributes of these names (arso.compare, arso.identify,
# ...) are the modules' main functions.
_MODULES = ["models", "discretize", "observability", "placement", "runtime", "designs", "lag", "kalman_design",
            "simulate", "feedback_design", "compare", "paper", "identify", "robustness", "export", "export_c",
            "frequency", "plotting", "setup_file", "rig_log", "excitation", "commission", "identify_rig"]

__all__ = _CORE + [name for module in _MODULES for name in _importlib.import_module(f"arso.{module}").__all__]
__all__ += ["plot_eigenvalue_cloud", "plot_robustness_histogram"]


def __getattr__(name: str) -> object:
    # The modules renamed after 0.1 (arso.design, .kalman, .plot) stay reachable as attributes
    # for one release; importing them warns. (arso.place is the function above.)
    from arso._deprecated import RENAMED

    if name in RENAMED:
        import importlib

        return importlib.import_module(f"arso.{name}")
    raise AttributeError(f"module 'arso' has no attribute {name!r}")
