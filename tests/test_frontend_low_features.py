"""Stretches of frames with too few features are found and reach run.json."""

from slamlens.frontend.frame_stats import FrameStats, low_feature_stretches


def test_low_feature_stretches_are_reported_with_their_times():
    counts = [100, 12, 8, 40, 5, 200, 3]
    stats = [FrameStats(frame=k, t_ns=1_000_000_000 + 50_000_000 * k, observations=n) for k, n in enumerate(counts)]
    stretches = low_feature_stretches(stats, 1_000_000_000, threshold=30)
    assert stretches == [{"start_s": 0.05, "frames": 2, "min_features": 8, "end_s": 0.1},
                         {"start_s": 0.2, "frames": 1, "min_features": 5, "end_s": 0.2},
                         {"start_s": 0.3, "frames": 1, "min_features": 3, "end_s": 0.3}]
    assert low_feature_stretches(stats[:1], 1_000_000_000) == []


def test_run_json_carries_the_stream_notes():
    from slamlens.frontend.frame_stats import stream_notes

    meta = {"low_feature_stretches": [{"start_s": 1.0, "end_s": 2.0, "frames": 21, "min_features": 4}], "skipped": [],
            "tracker": "klt"}
    assert stream_notes(meta) == {"low_feature_stretches": meta["low_feature_stretches"]}
    assert stream_notes(None) == {}
