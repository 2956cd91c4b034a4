"""Simulators: P2's torus scene and replays of real EuRoC trajectories, written as measurement streams."""
