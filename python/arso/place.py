"""Deprecated name of :mod:`arso.placement` (kept for one release; it warns on import).

``arso.place`` is now the function :func:`arso.placement.place`; calling this module runs it.
"""

from arso._deprecated import forward

forward(__name__, call="place")
