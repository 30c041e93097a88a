"""A wall contact obeys the symmetries of the physics it models: an oblique, spinning, frictional impact on a
tilted (and moving) plane is the horizontal one rotated (and carried along).

Rotation: the whole set-up turned by a rotation R (the wall's normal, the sphere's position, velocity and spin)
must come out as the unrotated run's result turned by R, to round-off; Galilean: a plane sliding in its own
plane with velocity u, met by a sphere moving at v + u, must give the fixed plane's result plus u. The
horizontal impact itself is checked against closed forms elsewhere (test_chung_ooi*.py, test_walls*.py); these
two catch a wrong component of the relative velocity, of the tangential spring or of the torque, which a plate
whose normal is z and whose velocity is 0 cannot show."""
import math

import numpy as np
import pytest
from dem_helpers import simulation, two_material_impact

SPHERE = (2.0e7, 0.3, 1500.0)          # a soft sphere (E, nu, rho): a long contact, few steps
PLATE = (2.0e11, 0.3, 7850.0)


def _rotation(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k @ k


def _impact(rot=np.eye(3), wall_velocity=(0.0, 0.0, 0.0), rolling=0.1):
    """The sphere hits the plane obliquely with spin, sticks and slips (friction 0.4), rolls against rolling
    friction, and leaves; the set-up turned by ``rot``; the plane moving at ``wall_velocity`` (in its own plane)
    and the sphere's velocity carried along with it.  Returns (velocity, spin, position) after the contact."""
    sc, hertz, _ = two_material_impact(SPHERE, PLATE, 0.01, 0.5, restitution=0.6, friction=0.4, vt=0.3,
                                       spin=(40.0, -25.0, 15.0), rolling=rolling, steps_per_contact=300)
    p = sc["particles"][0]
    u = np.asarray(wall_velocity, float)
    p["position"] = (rot @ (np.array(p["position"]) + [0.0, 0.0, 1e-5])).tolist()
    p["velocity"] = (rot @ (np.array(p["velocity"]) + [0.0, 0.2, 0.0]) + u).tolist()
    p["angular_velocity"] = (rot @ np.array(p["angular_velocity"])).tolist()
    w = sc["walls"][0]
    w["normal"] = (rot @ np.array(w["normal"], float)).tolist()
    w["velocity"] = u.tolist()
    _, sim = simulation(sc)
    contact = False
    for _ in range(3000):
        sim.run_steps(10)
        if sim.wall_overlap[0, 0] > 0.0:
            contact = True
        elif contact:
            break
    assert contact and sim.wall_overlap[0, 0] == 0.0, "the sphere must have hit the plane and left it"
    return sim.v[0].copy(), sim.w[0].copy(), sim.x[0].copy()


@pytest.fixture(scope="module")
def horizontal():
    return _impact()


def test_the_impact_does_what_an_oblique_frictional_impact_does(horizontal):
    """The reference is no trivial one: the sphere rebounds slower than it came, and friction and rolling
    resistance have changed its tangential velocity and its spin."""
    v, w, _ = horizontal
    assert 0.0 < v[2] < 0.5
    assert not np.allclose(v[:2], [0.3, 0.2], rtol=0.02) and not np.allclose(w, [40.0, -25.0, 15.0], rtol=0.02)


@pytest.mark.parametrize("axis, angle", [((1.0, 2.0, 3.0), 0.7), ((0.0, 1.0, 0.0), 2.0), ((1.0, -1.0, 0.2), 3.0)])
def test_a_rotated_impact_is_the_impact_rotated(horizontal, axis, angle):
    rot = _rotation(axis, angle)
    v, w, x = _impact(rot)
    v0, w0, x0 = horizontal
    scale = (np.linalg.norm(v0), np.linalg.norm(w0), np.linalg.norm(x0))
    assert np.allclose(v, rot @ v0, rtol=0.0, atol=1e-9 * scale[0])
    assert np.allclose(w, rot @ w0, rtol=0.0, atol=1e-9 * scale[1])
    assert np.allclose(x, rot @ (x0 + [0.0, 0.0, 0.0]), rtol=0.0, atol=1e-9 * scale[2])


@pytest.mark.parametrize("u", [(0.25, 0.0, 0.0), (0.0, -0.3, 0.0), (0.2, 0.1, 0.0)])
def test_a_plane_sliding_in_its_own_plane_carries_the_impact_along(horizontal, u):
    """A moving plane, and the same moving plane turned by a rotation (its velocity turned with it)."""
    v0, w0, _ = horizontal
    v, w, _ = _impact(wall_velocity=u)
    assert np.allclose(v - u, v0, rtol=0.0, atol=1e-9 * np.linalg.norm(v0))
    assert np.allclose(w, w0, rtol=0.0, atol=1e-9 * np.linalg.norm(w0))
    rot = _rotation((2.0, -1.0, 0.5), 1.1)
    ru = rot @ np.asarray(u)
    v, w, _ = _impact(rot, wall_velocity=ru)
    assert np.allclose(v - ru, rot @ v0, rtol=0.0, atol=1e-9 * np.linalg.norm(v0))
    assert np.allclose(w, rot @ w0, rtol=0.0, atol=1e-9 * np.linalg.norm(w0))
