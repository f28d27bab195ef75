"""The linear-system algebra of ``gustfmu_physics.lti``: feedback by signal names."""

from __future__ import annotations

import numpy as np
import pytest

from gustfmu_physics.lti import StateSpace


def _random_system(rng: np.random.Generator, n: int, inputs: tuple[str, ...], outputs: tuple[str, ...],
                   feedthrough: float = 0.3) -> StateSpace:
    A = rng.standard_normal((n, n)) - 3.0 * np.eye(n)
    return StateSpace(A, rng.standard_normal((n, len(inputs))), rng.standard_normal((len(outputs), n)),
                      feedthrough * rng.standard_normal((len(outputs), len(inputs))), inputs, outputs)


@pytest.mark.parametrize("commands", [("u",), ("u", "v")])
def test_feedback_equals_the_frequency_domain_loop(commands):
    """With feedthrough on both sides (an algebraic loop), the loop's response to w equals
    [(I - P_u K S)^-1 P_w ; K S (I - P_u K S)^-1 P_w] at every frequency, for one and two commands."""
    rng = np.random.default_rng(7)
    plant = _random_system(rng, 4, ("w", *commands), ("y1", "y2", "y3"))
    controller = _random_system(rng, 2, ("y3", "y1"), commands)
    loop = plant.feedback(controller)
    assert loop.input_names == ("w",) and loop.output_names == ("y1", "y2", "y3", *commands)
    S = np.zeros((2, 3))
    S[0, 2] = S[1, 0] = 1.0
    for s in (0.3j, 2.0 + 1.0j, 10.0j):
        P = np.column_stack([plant.transfer(s, name)[0] for name in ("w", *commands)])
        K = np.column_stack([controller.transfer(s, name)[0] for name in controller.input_names])
        y = np.linalg.solve(np.eye(3) - P[:, 1:] @ K @ S, P[:, 0])
        np.testing.assert_allclose(loop.transfer(s)[0], np.concatenate([y, K @ S @ y]), rtol=1e-10, atol=1e-12)


def test_feedback_refuses_unknown_signals_and_a_singular_loop():
    plant = StateSpace(-np.eye(1), np.ones((1, 2)), np.eye(1), np.array([[0.0, 1.0]]), ("w", "u"), ("y",))
    gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.eye(1), ("y",), ("u",))
    with pytest.raises(ValueError, match="singular"):
        plant.feedback(gain)  # u = y = x + u
    with pytest.raises(ValueError, match=r"\['z'\] are not outputs of the plant; valid: y"):
        plant.feedback(StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.eye(1), ("z",), ("u",)))
    with pytest.raises(ValueError, match=r"\['q'\] are not inputs of the plant; valid: w, u"):
        plant.feedback(StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.eye(1), ("y",), ("q",)))
