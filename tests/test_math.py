"""Rotation helpers on hand-worked values and invariants."""

import numpy as np
import pytest

from ceer_envs import math_np


def test_rotate_by_yaw_quarter_turn():
    q = math_np.quat_from_yaw(np.array([np.pi / 2]))
    np.testing.assert_allclose(math_np.quat_rotate(q, np.array([[1.0, 0, 0]])), [[0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(math_np.quat_rotate_inverse(q, np.array([[0, 1.0, 0]])), [[1, 0, 0]], atol=1e-12)
    assert math_np.yaw_from_quat(q)[0] == pytest.approx(np.pi / 2)


def test_projected_gravity_of_tilted_body():
    # rotation of 90 deg about x: body z axis points along world -y; gravity in body frame is -y_b... by hand:
    # R^T (0,0,-1) with R = Rx(90): R^T = Rx(-90) maps (0,0,-1) to (0,-1,0)
    q = np.array([[np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]])
    np.testing.assert_allclose(math_np.projected_gravity(q), [[0, -1, 0]], atol=1e-12)
    np.testing.assert_allclose(math_np.projected_gravity(np.array([[1.0, 0, 0, 0]])), [[0, 0, -1]])


def test_quat_mul_matches_rotation_composition():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(50, 4))
    b = rng.normal(size=(50, 4))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    v = rng.normal(size=(50, 3))
    np.testing.assert_allclose(math_np.quat_rotate(math_np.quat_mul(a, b), v),
                               math_np.quat_rotate(a, math_np.quat_rotate(b, v)), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(math_np.quat_rotate(a, v), axis=1), np.linalg.norm(v, axis=1))
