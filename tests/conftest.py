"""Test-suite configuration: property tests are derandomized so that CI is reproducible."""

from hypothesis import settings

settings.register_profile("rtverify", derandomize=True, deadline=None)
settings.load_profile("rtverify")
