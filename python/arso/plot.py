"""Deprecated name of :mod:`arso.plotting` (kept for one release; it warns on import)."""

from arso._deprecated import forward

forward(__name__)
