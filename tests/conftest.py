"""Shared pytest set-up: hypothesis profiles and the path to ../shared."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

# OCCT booleans take tens of milliseconds; a deadline would only measure the
# machine's noise. Examples are few per test and many tests sample.
settings.register_profile(
    "fabkernel",
    deadline=None,
    max_examples=int(os.environ.get("FABKERNEL_EXAMPLES", "25")),
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=bool(os.environ.get("CI")),
)
settings.load_profile("fabkernel")
