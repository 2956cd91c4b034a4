"""Estimators: the engine's policies (presets) and, once it lands, the engine that runs them."""
