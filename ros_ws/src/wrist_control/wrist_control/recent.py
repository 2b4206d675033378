"""The model's dynamics at the last few states asked for (ROS-free).

A control tick evaluates M, C, K, D, B, F at the desired state up to four times (the law, its rates ±1 ms
along the motion, the adaptation's quasi-static sample), and in a hold the desired state is the same tick
after tick. A model is immutable once built (wrist_model: the model/data split), so an answer for the same
(q, q̇, T) is the same answer: it is kept rather than computed again.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np


class RecentDynamics:
    """``model.dynamics(q, qd, tensions)``, remembering the last ``size`` distinct calls (exact keys)."""

    def __init__(self, model, size: int = 4) -> None:
        if size < 1:
            raise ValueError(f"size must be >= 1, got {size}")
        self.model = model
        self.size = size
        self._answers: OrderedDict[bytes, object] = OrderedDict()

    def __call__(self, q: np.ndarray, qd: np.ndarray, tensions: np.ndarray):
        q, qd, tensions = (np.ascontiguousarray(x, dtype=float) for x in (q, qd, tensions))
        key = q.tobytes() + qd.tobytes() + tensions.tobytes()
        answer = self._answers.get(key)
        if answer is None:
            answer = self.model.dynamics(q, qd, tensions)
            self._answers[key] = answer
            if len(self._answers) > self.size:
                self._answers.popitem(last=False)
        return answer
