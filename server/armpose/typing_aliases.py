"""Shape-named aliases for the arrays that cross module boundaries.

All are ``numpy.float64`` unless stated. ``N`` is the number of frames, ``K = 4`` the
number of candidate slots per frame (elbow root x wrist root).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Points2D = NDArray[np.float64]  # (N, 2) pixels
Points3D = NDArray[np.float64]  # (N, 3) metres
Rays = NDArray[np.float64]  # (N, 3) ray directions with z = 1 (camera frame)
Rotations = NDArray[np.float64]  # (N, 3, 3) or (3, 3)
JointAngles = NDArray[np.float64]  # (..., 4) radians
Flags = NDArray[np.uint32]  # (N, K) bit field, see armpose.solver.flags
