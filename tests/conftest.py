"""pytest configuration: tests import `reference` from this folder; CI runs hypothesis derandomised.

Hypothesis profiles (``HYPOTHESIS_PROFILE=name``, or ``CI=true`` for ``ci``):

* ``ci``: the same examples every run, so a red build is reproducible.
* ``explore`` (``make explore``): fresh random examples and ``EXPLORE_FACTOR`` (default 25;
  the environment variable of that name overrides it) times as many of them, to find what
  the fixed examples miss. A failure it finds is pinned in the test
  with ``@example(...)`` so that CI keeps it.

Without either, local runs draw fresh examples at the tests' own counts.
"""

import os

from hypothesis import settings

EXPLORE_FACTOR = int(os.environ.get("EXPLORE_FACTOR", "25"))

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
# The tests' counts are relative to max_examples (strategies.example_count); hypothesis's default is 100.
settings.register_profile("explore", max_examples=100 * EXPLORE_FACTOR, derandomize=False, deadline=None,
                          print_blob=True)
_profile = os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else None)
if _profile:
    settings.load_profile(_profile)
