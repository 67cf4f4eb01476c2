"""Shared test settings: the hypothesis profile (no example database in the repository)."""
import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "frontal",
    database=None,  # nothing is written under .hypothesis/
    deadline=None,  # each call has its own wall-clock bound (tests/test_properties.py)
    max_examples=int(os.environ.get("FRONTAL_HYPOTHESIS_EXAMPLES", "100")),
    derandomize=os.environ.get("CI", "").lower() == "true",  # CI: the same cases every run
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    print_blob=True,
)
settings.load_profile("frontal")
