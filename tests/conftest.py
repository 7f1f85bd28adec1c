"""Test-wide settings.

Property tests draw the same examples on every run (deterministic CI), and every plan compiled
by the suite checks that each module writes its outputs in the pass it declares, so the shared
inputs never see a value a copy would not have delivered.
"""

import os

import pytest
from child_process import kill_leftovers
from hypothesis import settings

os.environ.setdefault("MCAFRAME_CHECK_PASSES", "1")

settings.register_profile("mcaframe", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("mcaframe")


@pytest.fixture(autouse=True)
def _no_child_process_left_behind():
    """A failing test must not leave a child process of tests/child_process.py running."""
    yield
    kill_leftovers()
