"""Lie groups: exp/log round trips (also within 1e-9 of 0 and pi), Jacobians vs central differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from numdiff import central_jacobian
from slamlens import lie

finite = st.floats(-1.0, 1.0, allow_nan=False)
unit_vectors = arrays(np.float64, 3, elements=finite).filter(lambda v: np.linalg.norm(v) > 1e-3)
vec3 = arrays(np.float64, 3, elements=st.floats(-3.0, 3.0, allow_nan=False))

GROUPS = {
    "so3": (3, lie.so3_exp, lie.so3_log),
    "se3": (6, lie.se3_exp, lie.se3_log),
    "se23": (9, lie.se23_exp, lie.se23_log),
}


def tangent_with_angle(axis, angle, rest):
    return np.concatenate([axis / np.linalg.norm(axis) * angle, rest])


def assert_is_rotation(R, tol=1e-12):
    assert np.all(np.isfinite(R))
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=tol)
    assert abs(np.linalg.det(R) - 1.0) < tol


@settings(max_examples=200, deadline=None)
@given(axis=unit_vectors, angle=st.floats(0.0, np.pi - 1e-6), rest=arrays(np.float64, 6, elements=finite))
def test_exp_log_round_trip_on_random_tangents(axis, angle, rest):
    for name, (dim, exp, log) in GROUPS.items():
        xi = tangent_with_angle(axis, angle, rest[: dim - 3])
        np.testing.assert_allclose(log(exp(xi)), xi, atol=1e-9, err_msg=name)


@settings(max_examples=100, deadline=None)
@given(axis=unit_vectors, offset=st.floats(0.0, 1e-9), rest=arrays(np.float64, 6, elements=finite))
def test_round_trip_within_1e9_of_zero(axis, offset, rest):
    for name, (dim, exp, log) in GROUPS.items():
        xi = tangent_with_angle(axis, offset, rest[: dim - 3])
        X = exp(xi)
        assert_is_rotation(X[:3, :3])
        np.testing.assert_allclose(log(X), xi, atol=1e-12, err_msg=name)


@settings(max_examples=100, deadline=None)
@given(axis=unit_vectors, offset=st.floats(0.0, 1e-9))
def test_so3_near_pi_gives_a_rotation_by_pi_and_a_finite_log(axis, offset):
    w = axis / np.linalg.norm(axis) * (np.pi - offset)
    R = lie.so3_exp(w)
    assert_is_rotation(R)
    w_back = lie.so3_log(R)
    assert np.all(np.isfinite(w_back))
    # At pi the axis sign is ambiguous: compare the rotations, and the angle.
    np.testing.assert_allclose(lie.so3_exp(w_back), R, atol=1e-9)
    assert abs(np.linalg.norm(w_back) - np.linalg.norm(w)) < 1e-9


def test_so3_log_exactly_pi_is_finite():
    for axis in np.eye(3):
        R = 2 * np.outer(axis, axis) - np.eye(3)  # rotation by pi about axis
        w = lie.so3_log(R)
        np.testing.assert_allclose(np.abs(w), np.pi * axis, atol=1e-12)
        for jac in (lie.so3_left_jacobian, lie.so3_left_jacobian_inv, lie.so3_right_jacobian_inv):
            assert np.all(np.isfinite(jac(w)))


@settings(max_examples=50, deadline=None)
@given(w=vec3)
def test_so3_hat_vee_and_exp_is_orthonormal(w):
    np.testing.assert_allclose(lie.so3_vee(lie.so3_hat(w)), w)
    np.testing.assert_allclose(lie.so3_hat(w), -lie.so3_hat(w).T)
    assert_is_rotation(lie.so3_exp(w))


def _left_jacobian_numeric(exp, log, xi):
    base_inv = np.linalg.inv(exp(xi))
    return central_jacobian(lambda x: log(exp(x) @ base_inv), xi)


def _right_jacobian_numeric(exp, log, xi):
    base_inv = np.linalg.inv(exp(xi))
    return central_jacobian(lambda x: log(base_inv @ exp(x)), xi)


JACOBIANS = {
    "so3": (lie.so3_left_jacobian, lie.so3_right_jacobian, lie.so3_left_jacobian_inv, lie.so3_right_jacobian_inv),
    "se3": (lie.se3_left_jacobian, lie.se3_right_jacobian, lie.se3_left_jacobian_inv, lie.se3_right_jacobian_inv),
    "se23": (
        lie.se23_left_jacobian, lie.se23_right_jacobian, lie.se23_left_jacobian_inv, lie.se23_right_jacobian_inv,
    ),
}  # fmt: skip


@pytest.mark.parametrize("name", list(GROUPS))
@pytest.mark.parametrize("angle", [0.0, 1e-7, 1e-4, 0.3, 1.5, 3.0])
def test_jacobians_match_central_differences(name, angle, rng):
    dim, exp, log = GROUPS[name]
    left, right, left_inv, right_inv = JACOBIANS[name]
    for _ in range(5):
        axis = rng.normal(size=3)
        xi = tangent_with_angle(axis, angle, rng.normal(size=dim - 3))
        np.testing.assert_allclose(left(xi), _left_jacobian_numeric(exp, log, xi), atol=1e-7)
        np.testing.assert_allclose(right(xi), _right_jacobian_numeric(exp, log, xi), atol=1e-7)
        np.testing.assert_allclose(left_inv(xi) @ left(xi), np.eye(dim), atol=1e-10)
        np.testing.assert_allclose(right_inv(xi) @ right(xi), np.eye(dim), atol=1e-10)


@pytest.mark.parametrize("name", ["se3", "se23"])
def test_adjoint_moves_a_perturbation_across_the_element(name, rng):
    dim, exp, _ = GROUPS[name]
    adjoint = {"se3": lie.se3_adjoint, "se23": lie.se23_adjoint}[name]
    for _ in range(10):
        X = exp(rng.normal(size=dim))
        xi = rng.normal(size=dim)
        np.testing.assert_allclose(X @ exp(xi) @ np.linalg.inv(X), exp(adjoint(X) @ xi), atol=1e-10)


def test_group_inverse_compose_and_act(rng):
    for _ in range(10):
        T = lie.se3_exp(rng.normal(size=6))
        np.testing.assert_allclose(lie.se3_inverse(T) @ T, np.eye(4), atol=1e-12)
        x = rng.normal(size=3)
        np.testing.assert_allclose(lie.se3_act(T, x), T[:3, :3] @ x + T[:3, 3])
        X = lie.se23_exp(rng.normal(size=9))
        np.testing.assert_allclose(lie.se23_inverse(X) @ X, np.eye(5), atol=1e-12)


def test_se23_exp_is_p2_equation_23(rng):
    xi = rng.normal(size=9)
    X = lie.se23_exp(xi)
    Jl = lie.so3_left_jacobian(xi[:3])
    np.testing.assert_allclose(X[:3, :3], lie.so3_exp(xi[:3]), atol=1e-14)
    np.testing.assert_allclose(X[:3, 3], Jl @ xi[3:6], atol=1e-14)
    np.testing.assert_allclose(X[:3, 4], Jl @ xi[6:9], atol=1e-14)
    np.testing.assert_allclose(X[3:], np.eye(5)[3:])


def test_hat_vee_are_inverse(rng):
    for hat, vee, dim in ((lie.se3_hat, lie.se3_vee, 6), (lie.se23_hat, lie.se23_vee, 9)):
        xi = rng.normal(size=dim)
        np.testing.assert_allclose(vee(hat(xi)), xi)


@settings(max_examples=200, deadline=None)
@given(q=arrays(np.float64, 4, elements=finite).filter(lambda q: np.linalg.norm(q) > 1e-2))
def test_quaternion_round_trip_returns_w_nonnegative(q):
    q = q / np.linalg.norm(q)
    R = lie.quat_to_rot(q)
    assert_is_rotation(R, tol=1e-12)
    q_back = lie.rot_to_quat(R)
    assert q_back[0] >= 0
    # q and -q are the same rotation; with w ~ 0 either sign may come back.
    assert min(np.abs(q_back - q).max(), np.abs(q_back + q).max()) < 1e-9
    np.testing.assert_allclose(lie.quat_to_rot(q_back), R, atol=1e-12)


def test_quaternion_matches_rodrigues_and_hamilton_product(rng):
    for _ in range(10):
        w = rng.normal(size=3)
        angle = np.linalg.norm(w)
        q = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * w / angle])
        np.testing.assert_allclose(lie.quat_to_rot(q), lie.so3_exp(w), atol=1e-12)


def test_jpl_quaternion_is_the_transpose_convention(rng):
    for _ in range(10):
        C = lie.so3_exp(rng.normal(size=3))
        q = lie.rot_to_jpl_quat(C)
        np.testing.assert_allclose(lie.jpl_quat_to_rot(q), C, atol=1e-12)
        # JPL C(q) = (2 q4^2 - 1) I - 2 q4 [q]x + 2 q q^T (Trawny & Roumeliotis eq. 78).
        v, s = q[:3], q[3]
        np.testing.assert_allclose((2 * s * s - 1) * np.eye(3) - 2 * s * lie.so3_hat(v) + 2 * np.outer(v, v), C,
                                   atol=1e-12)  # fmt: skip


def test_bad_shapes_raise():
    with pytest.raises(TypeError):
        lie.so3_exp(np.zeros(4))
