"""File formats: calibration YAML, TUM trajectories, the measurement stream."""
