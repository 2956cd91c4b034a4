"""Stereo visual front ends on real images (BRISK as in P1, and KLT), writing the measurement stream."""
