"""Documented usage, type-checked with ``mypy --strict`` by ``make typecheck`` (not a test module).

Each line is written as the docstrings show it (lists where the docs pass lists), so a hint
that is narrower than the documented usage fails the type check.
"""

import numpy as np

import arso

chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [100.0] * 3, [0.05] * 3)
design = arso.design_arso(chain, np.array([-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j, -100 + 150j, -100 - 150j]),
                          1e-3)
version: str = arso.__version__
system = arso.estimator_system(design)
