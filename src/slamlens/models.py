"""Sensor models (C++ ``cpp/slamlens/models``): cameras; IMU preintegration and landmarks as they land."""

from slamlens import _core

Camera = _core.models.Camera
