"""The model's answers kept for the states a tick asks for again."""

import numpy as np
import pytest

from wrist_control.recent import RecentDynamics


class CountingModelDouble:
    """Test double of a model: counts its evaluations, answers a fresh object each time."""

    def __init__(self) -> None:
        self.calls = 0

    def dynamics(self, q, qd, tensions):
        self.calls += 1
        return {"q": np.array(q), "call": self.calls}


def test_the_same_state_is_evaluated_once_and_a_different_one_again():
    model = CountingModelDouble()
    recent = RecentDynamics(model, size=2)
    q, qd, tensions = np.zeros(3), np.zeros(3), np.ones(2)
    first = recent(q, qd, tensions)
    assert recent(q.copy(), qd.copy(), tensions.copy()) is first
    assert model.calls == 1
    moved = recent(q + 1e-12, qd, tensions)  # any change of the state is a new evaluation
    assert moved is not first and model.calls == 2
    assert recent(q, qd, tensions + 1.0) is not first and model.calls == 3


def test_the_oldest_answer_is_forgotten_beyond_the_size():
    model = CountingModelDouble()
    recent = RecentDynamics(model, size=2)
    states = [np.full(2, float(k)) for k in range(3)]
    for q in states:
        recent(q, np.zeros(2), np.zeros(1))
    recent(states[2], np.zeros(2), np.zeros(1))
    assert model.calls == 3
    recent(states[0], np.zeros(2), np.zeros(1))  # evicted: evaluated again
    assert model.calls == 4


def test_a_size_below_one_is_refused():
    with pytest.raises(ValueError, match="size must be >= 1"):
        RecentDynamics(CountingModelDouble(), size=0)
