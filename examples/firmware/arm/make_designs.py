"""Writes the designs the QEMU test runs, with ``arso.to_c``: one directory per size.

* ``nx8``: the ARSO of the paper's chain designed in discrete time on the full system
  (actuator + 3 masses, 8 states), predictor form.
* ``nx9``: the recommended lag-compensated design of the paper's chain (6 plant states,
  2 DOB error states, 1 RFOB state), current form.
* ``nx7``: the lag-compensated design of a 2-mass chain (4 + 2 + 1 states), current form.

Usage: ``python make_designs.py OUT_DIR [SIZE ...]`` (default sizes: 8 9 7). With
``ARSO_CHECK_ON_TARGET=1`` in the environment the designs pass ``ARSO_INIT_REQUIRE_STABLE``
(for a library built with the ``stability-check`` feature).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import arso

TS = 1e-3
# Wide enough never to clamp the normal samples of the run; the run's 1 km spike is clamped.
BOUNDS = ((-0.1, 0.1), (-3.0, 3.0))


def design(nx: int) -> object:
    if nx == 8:
        chain = arso.paper_chain()
        poles = list(arso.modal_poles(chain)) + [-628.0, -700.0]
        return arso.design_arso(chain, poles, TS, form="predictor", view="full")
    if nx == 9:
        chain = arso.paper_chain()
        return arso.design_lag_compensated(chain, arso.modal_poles(chain), TS, form="current")
    if nx == 7:
        chain = arso.MassSpringChain(0.059, 6.43, [0.019, 0.019], [300.0, 250.0], [0.10, 0.08])
        return arso.design_lag_compensated(chain, arso.modal_poles(chain), TS, form="current")
    raise SystemExit(f"no test design with {nx} states (have 7, 8, 9)")


def main(argv: list[str]) -> None:
    out = Path(argv[0])
    for nx in [int(a) for a in argv[1:]] or [8, 9, 7]:
        d = design(nx)
        if d.nstates != nx:  # type: ignore[attr-defined]
            raise SystemExit(f"design for {nx} states has {d.nstates}")  # type: ignore[attr-defined]
        folder = out / f"nx{nx}"
        folder.mkdir(parents=True, exist_ok=True)
        arso.to_c(d, folder, bounds=BOUNDS, check_on_target=os.environ.get("ARSO_CHECK_ON_TARGET") == "1")
        print(f"nx{nx}: {d.method} design, {nx} states, {d.form} form")  # type: ignore[attr-defined]


if __name__ == "__main__":
    main(sys.argv[1:])
