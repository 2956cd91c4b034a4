"""Thin numpy-friendly wrappers around the compiled functions: accept lists and any real dtype."""

import functools

import numpy as np


def as_float_args(fn):
    """Wrap a compiled function so every positional array-like argument is passed as float64."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        converted = [np.asarray(a, dtype=np.float64) if not np.isscalar(a) else a for a in args]
        return fn(*converted, **kwargs)

    return wrapper


def export_all(module, names, namespace):
    """Put float-converting wrappers of ``module.name`` for every name into ``namespace``."""
    for name in names:
        namespace[name] = as_float_args(getattr(module, name))
