"""Observer designs for the runtime, gathered in one namespace.

Every design returns an :class:`ObserverDesign` (:mod:`arso.observer_design`), whose
``build()`` constructs the Rust runtime. The discrete ARSO design lives in
:mod:`arso.discrete_design`, the paper-form design in :mod:`arso.paper_form`, the design
model in :mod:`arso.design_model` and the paper's error dynamics (eqs. 11-14) in
:mod:`arso.paper_error_dynamics`; this module re-exports their names.
"""

from __future__ import annotations

from .design_model import RuntimeModel, runtime_model
from .discrete_design import design_arso
from .discrete_design import placed_design as placed_design
from .observer_design import ObserverDesign
from .observer_design import check_gain as check_gain
from .observer_design import check_realisable as check_realisable
from .observer_design import default_filters as default_filters
from .paper_error_dynamics import PAPER_M, paper_error_matrix, paper_gain_to_state_gain, state_gain_to_paper_gain
from .paper_form import PaperFormDesign, design_paper_form
# Re-exported for the modules and scripts that import the runtime parameters from here.
from .runtime import DOBParams as DOBParams
from .runtime import RFOBParams as RFOBParams

__all__ = [
    "RuntimeModel", "ObserverDesign", "PaperFormDesign",
    "runtime_model", "paper_error_matrix", "paper_gain_to_state_gain", "state_gain_to_paper_gain",
    "design_paper_form", "design_arso", "PAPER_M",
]

