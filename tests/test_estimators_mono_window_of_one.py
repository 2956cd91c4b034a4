"""A window of one state (ekf, iekf) on a monocular stream is refused at configuration time with the reason
(engine_settings.cpp): a new mono landmark rests on two consecutive views and the older is marginalized before
the update, so gating out the newer one leaves it undetermined -- on P2's mono torus that singular landmark
block stopped the runs after 3-7 s. Mono runs need a window of two or more states, or the MSCKF."""

import pytest

from slamlens.estimators.runner import run_stream
from slamlens.sim.torus import simulate_torus


@pytest.fixture(scope="module")
def mono_torus_seed1(tmp_path_factory):
    folder = tmp_path_factory.mktemp("mono") / "torus"
    simulate_torus(folder, seed=1, duration=4.0, progress=False)
    return folder


@pytest.mark.parametrize("preset", ["ekf", "iekf"])
def test_window_of_one_on_mono_is_a_clear_error(preset, mono_torus_seed1, tmp_path):
    with pytest.raises(ValueError, match="window of one state .* monocular camera is not supported"):
        run_stream(mono_torus_seed1, tmp_path / preset, preset, progress=False)


def test_a_window_of_two_runs_on_mono(mono_torus_seed1, tmp_path):
    result = run_stream(mono_torus_seed1, tmp_path / "swf2", "swf", ["window=2"], progress=False)
    assert result.failure == "" and result.frames == 41
