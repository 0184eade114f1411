"""Deprecated name of :mod:`arso.designs` (kept for one release; it warns on import)."""

from arso._deprecated import forward

forward(__name__)
