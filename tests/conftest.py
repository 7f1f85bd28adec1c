"""Test-wide settings.

Property tests draw the same examples on every run (deterministic CI), and every plan compiled
by the suite checks that each module writes its outputs in the pass it declares, so the shared
inputs never see a value a copy would not have delivered.
"""

import os

from hypothesis import settings

os.environ.setdefault("MCAFRAME_CHECK_PASSES", "1")

settings.register_profile("mcaframe", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("mcaframe")
