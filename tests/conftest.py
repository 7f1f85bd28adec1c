"""Test-wide settings: property tests draw the same examples on every run (deterministic CI)."""

from hypothesis import settings

settings.register_profile("mcaframe", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("mcaframe")
