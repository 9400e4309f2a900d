"""Type tests for parameters checked at the boundary (one definition for every module).

A bool is an int to Python but never a meaningful number of squares, a
modulus or a tolerance here, so both tests refuse it.
"""
from __future__ import annotations

import numpy as np

__all__ = ["is_real", "is_count"]


def is_real(value) -> bool:
    """Whether ``value`` is a real number (Python or numpy int or float, not bool)."""
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


def is_count(value) -> bool:
    """Whether ``value`` is an integer (Python or numpy, not bool)."""
    return not isinstance(value, bool) and isinstance(value, (int, np.integer))
