"""Datasets: EuRoC ASL folders and where the shared data lives."""
