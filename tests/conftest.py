"""Shared fixtures: a seeded generator, the shared EuRoC data folder (tests needing it are skipped when it is
absent), and the small simulated streams the estimator tests share (made once per session)."""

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


@pytest.fixture(scope="session")
def clean_replay(tmp_path_factory):
    from estimator_streams import replay_stream

    return replay_stream(tmp_path_factory.mktemp("clean") / "stream", noise=False, exact_prior=True)


@pytest.fixture(scope="session")
def noisy_replay(tmp_path_factory):
    from estimator_streams import replay_stream

    return replay_stream(tmp_path_factory.mktemp("noisy") / "stream", seed=3, noise=True)


@pytest.fixture(scope="session")
def mono_torus(tmp_path_factory):
    """P2's monocular torus scene, 4 s."""
    from slamlens.sim.torus import simulate_torus

    folder = tmp_path_factory.mktemp("torus") / "stream"
    simulate_torus(folder, seed=5, duration=4.0, progress=False)
    return folder
