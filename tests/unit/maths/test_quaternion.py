"""sightline.quaternion: scalar-first device->ENU quaternions and their helpers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from sightline import quaternion as qt

I4 = np.array([1.0, 0.0, 0.0, 0.0])
quat = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=4).filter(
    lambda v: np.linalg.norm(v) > 0.1
)
vec3 = st.lists(st.floats(-10.0, 10.0, allow_nan=False), min_size=3, max_size=3)


def same_rotation(p, q, atol=1e-12):
    """Unit quaternions p and q represent the same rotation (q or -q)."""
    p, q = np.asarray(p), np.asarray(q)
    return np.allclose(p, q, atol=atol) or np.allclose(p, -q, atol=atol)


def sandwich(q, v):
    """v' = q (0, v) q*: the definition, independent of to_matrix."""
    qv = np.concatenate([[0.0], v])
    return qt.multiply(qt.multiply(q, qv), qt.conjugate(q))[1:]


def random_quats(rng, n):
    return qt.normalize(rng.normal(size=(n, 4)))


def test_normalize():
    q = qt.normalize([[-2.0, 0.0, 0.0, 0.0], [0.0, 3.0, 4.0, 0.0]])
    np.testing.assert_allclose(q, [[1, 0, 0, 0], [0, 0.6, 0.8, 0]])


def test_multiply_hamilton_units():
    i, j, k = np.eye(4)[1], np.eye(4)[2], np.eye(4)[3]
    np.testing.assert_allclose(qt.multiply(i, j), k)
    np.testing.assert_allclose(qt.multiply(j, k), i)
    np.testing.assert_allclose(qt.multiply(k, i), j)
    np.testing.assert_allclose(qt.multiply(j, i), -k)
    np.testing.assert_allclose(qt.multiply(i, i), -I4)


def test_multiply_identity_inverse_associative(rng):
    p, q, r = random_quats(rng, 3)
    np.testing.assert_allclose(qt.multiply(I4, q), q)
    np.testing.assert_allclose(qt.multiply(q, qt.conjugate(q)), I4, atol=1e-15)
    np.testing.assert_allclose(
        qt.multiply(qt.multiply(p, q), r), qt.multiply(p, qt.multiply(q, r)), atol=1e-15
    )
    assert qt.multiply(random_quats(rng, 6).reshape(2, 3, 4), q).shape == (2, 3, 4)


@given(quat, vec3)
def test_rotate_matches_sandwich_and_matrix(q, v):
    q = qt.normalize(q)
    v = np.asarray(v)
    np.testing.assert_allclose(qt.rotate(q, v), sandwich(q, v), atol=1e-12)
    np.testing.assert_allclose(qt.rotate(q, v), qt.to_matrix(q) @ v, atol=1e-12)


def test_matrix_is_a_rotation_and_round_trips(rng):
    q = random_quats(rng, 50)
    r = qt.to_matrix(q)
    assert r.shape == (50, 3, 3)
    np.testing.assert_allclose(
        r @ np.swapaxes(r, -1, -2), np.broadcast_to(np.eye(3), r.shape), atol=1e-14
    )
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-14)
    back = qt.from_matrix(r)
    assert np.all(back[:, 0] >= 0)
    for a, b in zip(back, q, strict=True):
        assert same_rotation(a, b, atol=1e-12)
    assert qt.from_matrix(r.reshape(5, 10, 3, 3)).shape == (5, 10, 4)


def test_rotation_about_up_by_90_deg():
    q = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])  # +90 deg about +z (up)
    np.testing.assert_allclose(qt.rotate(q, [1.0, 0.0, 0.0]), [0, 1, 0], atol=1e-15)  # E -> N
    np.testing.assert_allclose(qt.to_rotvec(q), [0, 0, np.pi / 2], atol=1e-15)


@given(vec3)
def test_rotvec_round_trip(rv):
    rv = np.asarray(rv)
    assume(np.linalg.norm(rv) < np.pi - 1e-6)
    q = qt.from_rotvec(rv)
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, rtol=1e-14)
    np.testing.assert_allclose(qt.to_rotvec(q), rv, atol=1e-12)


def test_rotvec_small_and_zero_angles(rng):
    np.testing.assert_allclose(qt.from_rotvec([0.0, 0.0, 0.0]), I4)
    np.testing.assert_allclose(qt.to_rotvec(I4), [0, 0, 0])
    rv = np.array([1e-14, -2e-14, 3e-14])
    np.testing.assert_allclose(qt.to_rotvec(qt.from_rotvec(rv)), rv, rtol=1e-9, atol=1e-28)
    q = random_quats(rng, 20)
    for a, b in zip(qt.from_rotvec(qt.to_rotvec(q)), q, strict=True):
        assert same_rotation(a, b)


def test_slerp_endpoints_and_midpoint(rng):
    q0, q1 = random_quats(rng, 2)
    assert same_rotation(qt.slerp(q0, q1, 0.0), q0)
    assert same_rotation(qt.slerp(q0, q1, 1.0), q1)
    assert same_rotation(qt.slerp(q0, -q1, 1.0), q1)  # the sign of q1 does not matter
    # constant rate along the shortest arc: the angle from q0 grows linearly with frac
    full = np.linalg.norm(qt.to_rotvec(qt.multiply(qt.conjugate(q0), q1)))
    for f in (0.25, 0.5, 0.8):
        qf = qt.slerp(q0, q1, f)
        ang = np.linalg.norm(qt.to_rotvec(qt.multiply(qt.conjugate(q0), qf)))
        np.testing.assert_allclose(ang, f * full, atol=1e-12)
    # about a fixed axis: halfway between 0 and 90 deg is 45 deg
    qa = qt.from_rotvec([0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(qt.to_rotvec(qt.slerp(I4, qa, 0.5)), [0, 0, np.pi / 4], atol=1e-15)


def test_slerp_batched(rng):
    q0, q1 = random_quats(rng, 8).reshape(2, 4, 4)
    out = qt.slerp(q0, q1, np.linspace(0, 1, 4))
    assert out.shape == (4, 4)
    assert same_rotation(out[0], q0[0]) and same_rotation(out[-1], q1[-1])


# --- yaw / pitch / roll: yaw = azimuth of device +y, pitch = its elevation, Android roll ---


def test_ypr_identity_points_device_y_north():
    q = qt.from_ypr_deg(0.0, 0.0, 0.0)
    np.testing.assert_allclose(q, I4, atol=1e-15)
    np.testing.assert_allclose(qt.rotate(q, [0.0, 1.0, 0.0]), [0, 1, 0], atol=1e-15)


def test_ypr_yaw_is_clockwise_from_north():
    # phone flat, screen up, top edge pointing east: yaw 90; the right edge then points south
    q = qt.from_ypr_deg(90.0, 0.0, 0.0)
    np.testing.assert_allclose(qt.rotate(q, [0.0, 1.0, 0.0]), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(qt.rotate(q, [1.0, 0.0, 0.0]), [0, -1, 0], atol=1e-15)
    np.testing.assert_allclose(qt.rotate(q, [0.0, 0.0, 1.0]), [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(qt.to_ypr_deg(q), [90.0, 0.0, 0.0], atol=1e-12)


def test_ypr_pitch_raises_the_top_edge():
    q = qt.from_ypr_deg(0.0, 30.0, 0.0)
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    np.testing.assert_allclose(qt.rotate(q, [0.0, 1.0, 0.0]), [0, c, s], atol=1e-15)
    # screen normal tilts back toward south
    np.testing.assert_allclose(qt.rotate(q, [0.0, 0.0, 1.0]), [0, -s, c], atol=1e-15)


def test_ypr_roll_about_device_y():
    # roll 90 about device y (top edge stays north): the screen normal turns east, x goes down
    q = qt.from_ypr_deg(0.0, 0.0, 90.0)
    np.testing.assert_allclose(qt.rotate(q, [0.0, 1.0, 0.0]), [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(qt.rotate(q, [0.0, 0.0, 1.0]), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(qt.rotate(q, [1.0, 0.0, 0.0]), [0, 0, -1], atol=1e-15)
    np.testing.assert_allclose(qt.to_ypr_deg(q), [0.0, 0.0, 90.0], atol=1e-12)


def test_ypr_matches_hand_computed_matrix():
    y, p, r = np.radians([40.0, -25.0, 15.0])
    rz = np.array([[np.cos(y), np.sin(y), 0], [-np.sin(y), np.cos(y), 0], [0, 0, 1]])  # Rz(-yaw)
    rx = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    ry = np.array([[np.cos(r), 0, np.sin(r)], [0, 1, 0], [-np.sin(r), 0, np.cos(r)]])
    np.testing.assert_allclose(
        qt.to_matrix(qt.from_ypr_deg(40.0, -25.0, 15.0)), rz @ rx @ ry, atol=1e-15
    )
    # the device +y axis: azimuth 40, elevation -25
    up = qt.rotate(qt.from_ypr_deg(40.0, -25.0, 15.0), [0.0, 1.0, 0.0])
    np.testing.assert_allclose(np.degrees(np.arctan2(up[0], up[1])), 40.0)
    np.testing.assert_allclose(np.degrees(np.arcsin(up[2])), -25.0)


@given(
    st.floats(0.0, 359.9, allow_nan=False),
    st.floats(-89.0, 89.0, allow_nan=False),
    st.floats(-179.9, 179.9, allow_nan=False),
)
def test_ypr_round_trip(yaw, pitch, roll):
    q = qt.from_ypr_deg(yaw, pitch, roll)
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, rtol=1e-14)
    y2, p2, r2 = qt.to_ypr_deg(q)
    assert abs((y2 - yaw + 180.0) % 360.0 - 180.0) < 1e-8
    assert abs(p2 - pitch) < 1e-8
    assert abs((r2 - roll + 180.0) % 360.0 - 180.0) < 1e-8


@pytest.mark.parametrize("shape", [(), (5,), (2, 3)])
def test_ypr_shapes(shape):
    q = qt.from_ypr_deg(np.full(shape, 10.0), np.full(shape, 5.0), np.zeros(shape))
    assert q.shape == shape + (4,)
    assert qt.to_ypr_deg(q).shape == shape + (3,)
