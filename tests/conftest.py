"""Shared test settings: a hypothesis profile without deadlines.

The CI machine has two slow, shared cores; a per-example deadline would make
property tests fail on timing alone.  ``HYPOTHESIS_PROFILE=dev`` runs fewer
examples while working on a test.
"""

import os

from hypothesis import settings

settings.register_profile("ci", deadline=None)
settings.register_profile("dev", deadline=None, max_examples=20)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
