"""Shared fixtures: small configs of the thesis scene."""

import pytest

from snoflo.solver import RunConfig


def thesis(**sections) -> RunConfig:
    """The thesis scene with some sections overridden, e.g. thesis(drive={...})."""
    return RunConfig.model_validate(sections)


@pytest.fixture
def short_thesis():
    """40 kPa (dense, many multi-contacts), 20 ms in two intervals."""
    return thesis(drive={"overburden": 40000}, run={"duration": 0.02, "interval": 0.01})
