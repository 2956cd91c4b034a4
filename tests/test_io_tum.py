"""TUM trajectories: round trip, evo reads what we write, and malformed rows are named by line."""

import numpy as np
import pytest

from slamlens import lie
from slamlens.io.errors import InputFileError
from slamlens.io.tum import Trajectory, read_tum, write_tum


def _random_trajectory(rng, n=20):
    q = np.array([lie.rot_to_quat(lie.so3_exp(rng.normal(size=3))) for _ in range(n)])
    return Trajectory(t=1e9 + np.arange(n) * 0.05, p=rng.normal(size=(n, 3)), q_wxyz=q)


def test_round_trip(tmp_path, rng):
    traj = _random_trajectory(rng)
    write_tum(tmp_path / "t.txt", traj, header="test")
    back = read_tum(tmp_path / "t.txt")
    np.testing.assert_allclose(back.t, traj.t, atol=1e-9)
    np.testing.assert_allclose(back.p, traj.p, atol=1e-9)
    np.testing.assert_allclose(back.q_wxyz, traj.q_wxyz, atol=1e-8)


def test_evo_reads_our_file_identically(tmp_path, rng):
    file_interface = pytest.importorskip("evo.tools.file_interface")
    traj = _random_trajectory(rng)
    write_tum(tmp_path / "t.txt", traj)
    evo_traj = file_interface.read_tum_trajectory_file(str(tmp_path / "t.txt"))
    np.testing.assert_allclose(evo_traj.timestamps, traj.t, atol=1e-9)
    np.testing.assert_allclose(evo_traj.positions_xyz, traj.p, atol=1e-9)
    np.testing.assert_allclose(evo_traj.orientations_quat_wxyz, traj.q_wxyz, atol=1e-8)


@pytest.mark.parametrize(
    "row,problem",
    [
        ("1.0 0 0 0 0 0 0", "expected 8 columns"),
        ("1.0 0 0 x 0 0 0 1", "not a number"),
        ("1.0 0 0 nan 0 0 0 1", "NaN"),
        ("1.0 0 0 0 0 0 0 2", "quaternion norm"),
        ("0.5 0 0 0 0 0 0 1", "does not increase"),
    ],
)
def test_malformed_rows_name_the_line(tmp_path, row, problem):
    path = tmp_path / "bad.txt"
    path.write_text("# header\n0.9 0 0 0 0 0 0 1\n" + row + "\n")
    with pytest.raises(InputFileError, match=f"bad.txt:3: .*{problem}"):
        read_tum(path)


def test_reads_openvins_trajectory_with_extra_columns():
    from slamlens.datasets.paths import shared_data_dir

    root = shared_data_dir(required=False)
    if root is None:
        pytest.skip("shared data not available")
    traj = read_tum(root / "trajectories/udel_gore.txt")
    assert len(traj) > 3000 and np.all(np.diff(traj.t) > 0)
