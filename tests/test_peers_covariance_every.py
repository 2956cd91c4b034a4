"""The peers' ``covariance_every`` setting: the marginal at frames 0, k, 2k, ... and the last one only, the states
unchanged at every frame, and NEES over the sampled frames equal to NEES over all frames at those stamps."""

from types import SimpleNamespace

import numpy as np
import pytest

from peer_streams import torus
from slamlens.eval import monte_carlo_from_dirs
from slamlens.io.run_output import read_run_output
from slamlens.eval.monte_carlo import run_errors
from slamlens.peers import PeerSettings, run_peer
from slamlens.peers.run import wants_covariance
from slamlens.settings_overrides import parse_overrides

pytest.importorskip("gtsam")

EVERY = 7  # does not divide the last index (100), so the last frame is an extra sample


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One noisy 10 s torus (101 frames) run by Inc. FLS with a covariance at every frame and every 7th."""
    root = tmp_path_factory.mktemp("every")
    stream = torus(root / "stream", seed=2, noise=True)
    full = run_peer("gtsam-inc-fls", stream, root / "full")
    sampled = run_peer("gtsam-inc-fls", stream, root / "sampled", {"covariance_every": EVERY})
    assert full.ok and sampled.ok, (full.message, sampled.message)
    return read_run_output(root / "full"), read_run_output(root / "sampled")


def test_frames_with_a_covariance():
    every = lambda k: SimpleNamespace(covariance=True, covariance_every=k)  # noqa: E731
    assert [i for i in range(11) if wants_covariance(every(3), i, 10)] == [0, 3, 6, 9, 10]
    assert [i for i in range(10) if wants_covariance(every(3), i, 9)] == [0, 3, 6, 9]
    assert all(wants_covariance(every(1), i, 10) for i in range(11))
    assert not any(wants_covariance(SimpleNamespace(covariance=False, covariance_every=1), i, 10) for i in range(11))


def test_sampled_series_has_the_sampled_stamps_and_the_same_states(runs):
    full, sampled = runs
    frames = sorted(set(range(0, 101, EVERY)) | {100})
    assert full.covariance.t_ns.size == len(full.states) == len(sampled.states) == 101
    np.testing.assert_array_equal(sampled.covariance.t_ns, full.states.t_ns[frames])
    # Querying the marginal does not change the smoother: the same states, bit for bit.
    for name in ("t_ns", "p", "q_wxyz", "v", "b_g", "b_a"):
        np.testing.assert_array_equal(getattr(sampled.states, name), getattr(full.states, name))
    np.testing.assert_allclose(sampled.covariance.covariance, full.covariance.covariance[frames], rtol=1e-12,
                               atol=1e-15)  # fmt: skip
    assert sampled.info["settings"]["covariance_every"] == EVERY
    # Both runs time every frame's parts (wall, per frame) and their CPU totals; no timing value is asserted.
    for run in runs:
        assert all(len(run.timing[key]) == 101 for key in run.timing["cpu_seconds"])
        assert all(np.isfinite(v) and v >= 0 for v in run.timing["cpu_seconds"].values())


def test_nees_over_sampled_frames_is_nees_over_all_frames_at_those_stamps(runs):
    full, sampled = runs
    e_full, e_sampled = run_errors(full.directory), run_errors(sampled.directory)
    pick = np.searchsorted(e_full.t_ns, e_sampled.t_ns)
    np.testing.assert_array_equal(e_full.t_ns[pick], e_sampled.t_ns)
    np.testing.assert_allclose(e_sampled.errors, e_full.errors[pick], rtol=0, atol=1e-12)
    mc_full, mc_sampled = monte_carlo_from_dirs([full.directory]), monte_carlo_from_dirs([sampled.directory])
    np.testing.assert_allclose(mc_sampled.t, mc_full.t[pick], rtol=0, atol=1e-12)
    for component in ("position", "orientation", "pose"):
        np.testing.assert_allclose(mc_sampled.nees[component], mc_full.nees[component][pick], rtol=1e-9)
    # The last-10 s average runs over the same window, sampled: frames 0, 7, ..., 98 and 100 of 0..100.
    window = mc_sampled.t >= mc_sampled.t[-1] - 10.0
    assert mc_sampled.t[-1] == mc_full.t[-1] and window.sum() == len(range(0, 101, EVERY)) + 1
    s = mc_sampled.summary(last_seconds=10.0)
    assert s["nees_pose"] == pytest.approx(float(np.mean(mc_full.nees["pose"][pick])), rel=1e-9)


@pytest.mark.parametrize("value", [0, -2, 1.5, True, "3"])
def test_covariance_every_must_be_a_positive_integer(value):
    with pytest.raises(ValueError, match="covariance_every"):
        PeerSettings.from_dict({"covariance_every": value})


def test_covariance_every_from_the_command_line():
    assert parse_overrides(PeerSettings, ["covariance_every=5"]) == {"covariance_every": 5}
    with pytest.raises(ValueError, match="covariance_every=2.5: expected an integer"):
        parse_overrides(PeerSettings, ["covariance_every=2.5"])
