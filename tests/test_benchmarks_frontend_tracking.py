"""benchmarks/frontend_tracking.py resumes only from streams its own front end wrote: a stream recorded by another
front-end version or other settings (a changed default, not only a ``--set``) is tracked again."""

from dataclasses import replace

from benchmark_scripts import load_benchmark

from slamlens.frontend import FrontendSettings
from slamlens.frontend.cache import frontend_identity

bench = load_benchmark("frontend_tracking")


def test_a_stream_is_reused_only_when_written_complete_by_the_same_front_end(tmp_path):
    settings = FrontendSettings()
    identity = frontend_identity("klt", settings)
    bench._record_cpu(tmp_path, 12.5, identity)
    assert bench._recorded_cpu(tmp_path, identity) is None  # no stream.yaml: the stream never completed
    (tmp_path / "stream.yaml").write_text("{}\n")
    assert bench._recorded_cpu(tmp_path, identity) == 12.5
    assert bench._recorded_cpu(tmp_path, frontend_identity("brisk", settings)) is None
    other_default = replace(settings, klt_window=settings.klt_window + 4)
    assert bench._recorded_cpu(tmp_path, frontend_identity("klt", other_default)) is None
    (tmp_path / bench.CPU_RECORD).write_text('{"cpu_s": 12.5}')  # recorded before the front end was named in it
    assert bench._recorded_cpu(tmp_path, identity) is None
