"""Old module names, kept for one release: each warns on import and forwards to its new module."""

from __future__ import annotations

import importlib
import sys
import types
import warnings
from collections.abc import Callable
from typing import Any

__all__: list[str] = []

#: Old submodule name -> new one (``arso.place`` is also the function :func:`arso.placement.place`).
RENAMED = {
    "place": "placement",
    "design": "designs",
    "kalman": "kalman_design",
    "plot": "plotting",
}


class _ForwardingModule(types.ModuleType):
    """A module object that reads its attributes from the renamed module.

    It is also callable when the old name doubles as a function: importing ``arso.place``
    rebinds the package attribute ``arso.place`` to this module (the import system does so
    after the module body has run), so the module itself must keep ``arso.place(A, C, p)``
    working.
    """

    def __getattr__(self, name: str) -> Any:
        return getattr(self.__dict__["_arso_target"], name)

    def __dir__(self) -> list[str]:
        return sorted(set(dir(self.__dict__["_arso_target"])) | set(self.__dict__))

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        function: Callable[..., Any] | None = self.__dict__.get("_arso_call")
        if function is None:
            raise TypeError(f"module {self.__name__!r} is not callable")
        return function(*args, **kwargs)


def forward(old: str, call: str | None = None) -> None:
    """Turn the (already executing) module ``old`` into a deprecated alias of its new name.

    Parameters
    ----------
    old : str
        Full name of the old module, e.g. ``"arso.place"`` (the caller's ``__name__``).
    call : str, optional
        Name of the function in the new module that calling the old module runs.
    """
    package, _, short = old.rpartition(".")
    new = f"{package}.{RENAMED[short]}"
    target = importlib.import_module(new)
    # stacklevel 3: past this function and the shim's body to the importing line (the
    # warnings machinery skips the import system's own frames).
    warnings.warn(f"module {old} is deprecated and will be removed in the next release; import {new} instead",
                  DeprecationWarning, stacklevel=3)
    module = sys.modules[old]
    module.__class__ = _ForwardingModule
    module.__dict__["_arso_target"] = target
    module.__dict__["_arso_call"] = getattr(target, call) if call is not None else None
