"""Shared pytest setup: the hypothesis profile every test runs under."""

import os

from hypothesis import settings

# Derandomized always, not only under CI: CI runs on a clean checkout with no example database,
# so random examples would make a run pass or fail by chance; the same fixed examples locally
# mean a failure seen in CI reproduces on any machine. Tests keep their own max_examples and
# deadline (a test's @settings overrides only what it names). To explore new random examples
# while developing: HYPOTHESIS_PROFILE=explore python -m pytest ...
settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
