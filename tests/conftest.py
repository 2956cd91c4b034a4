"""Shared fixtures: a seeded generator, and the shared EuRoC data folder (tests needing it are skipped when it is
absent)."""

import numpy as np
import pytest

from slamlens.datasets.paths import shared_data_dir


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def data_dir():
    path = shared_data_dir(required=False)
    if path is None:
        pytest.skip("shared data not available (set SLAMLENS_DATA)")
    return path


@pytest.fixture(scope="session")
def v101_head(data_dir):
    return data_dir / "euroc" / "V1_01_easy_head"
