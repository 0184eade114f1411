"""pytest configuration: tests import `reference` from this folder; CI runs hypothesis derandomised."""

import os

from hypothesis import settings

# CI (CI=true) draws the same examples every run, so a red build is reproducible; local runs
# keep exploring new examples.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
