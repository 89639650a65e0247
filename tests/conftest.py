"""Shared fixtures: derived models are computed once per test session."""

import numpy as np
import pytest

from irb140.derive import derive
from irb140.models import datasheet, paper


@pytest.fixture(scope="session")
def irb140_models():
    """Canonical models of both IRB 140 parameter sets, by name."""
    return {"paper": derive(paper(), count_ops=False), "datasheet": derive(datasheet(), count_ops=False)}


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)
