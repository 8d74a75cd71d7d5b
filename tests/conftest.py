"""Settings for every test (no Qt here: the core tests run without PySide6)."""

import os

from hypothesis import HealthCheck, settings

# CI runs the property tests on a fixed sequence of examples, so that a submission
# lands or not on its own merits; a developer's run explores new examples each time.
settings.register_profile("ci", derandomize=True, suppress_health_check=[HealthCheck.too_slow])
if os.environ.get("CI"):
    settings.load_profile("ci")
