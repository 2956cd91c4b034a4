"""Tables are parsed block by block (bounded memory): any block size gives the same arrays and the same errors."""

import numpy as np
import pytest

from slamlens.io.atomic import atomic_write
from slamlens.io.csv_table import read_table, time_table_spec
from slamlens.io.errors import InputFileError
from slamlens.io.imu import IMU_COLUMNS, ImuSamples, write_imu_rows

SPEC = time_table_spec(IMU_COLUMNS)


def _imu_file(path, t_ns):
    rng = np.random.default_rng(0)
    with atomic_write(path) as f:
        write_imu_rows(f, ImuSamples(np.asarray(t_ns, np.int64), rng.normal(size=(len(t_ns), 3)),
                                     rng.normal(size=(len(t_ns), 3))))  # fmt: skip
    return path


@pytest.mark.parametrize("block_rows", [1, 3, 7])
def test_block_size_does_not_change_the_table(tmp_path, block_rows):
    path = _imu_file(tmp_path / "imu.csv", np.arange(20) * 5_000_000)
    whole, blocks = read_table(path, SPEC, block_rows=10**6), read_table(path, SPEC, block_rows=block_rows)
    assert whole.keys() == blocks.keys()
    for key in whole:
        np.testing.assert_array_equal(blocks[key], whole[key])


def test_order_is_checked_across_a_block_boundary(tmp_path):
    t = np.arange(10) * 5_000_000
    t[6] = t[5]  # rows 5 and 6 fall in different blocks of 6 rows; the file line of row 6 is 8 (header = 1)
    path = _imu_file(tmp_path / "imu.csv", t)
    with pytest.raises(InputFileError, match=r"imu.csv:8: .*repeats"):
        read_table(path, SPEC, block_rows=6)
