"""Cycles' float32 constants (util/math_base.h) that several node files use."""

from __future__ import annotations

import numpy as np

from ...aa_core.rounding import FLT_EPSILON

F32 = np.float32
PI_F = np.float32(np.pi)  # M_PI_F
TAU_F = 6.2831854820251465  # M_2PI_F as float32
HALF_PI_F = 1.5707963705062866  # M_PI_2_F as float32

__all__ = ["F32", "FLT_EPSILON", "HALF_PI_F", "PI_F", "TAU_F"]
