"""Deprecated name of :mod:`arso.kalman_design` (kept for one release; it warns on import)."""

from arso._deprecated import forward

forward(__name__)
