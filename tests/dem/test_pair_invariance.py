"""A sphere-sphere contact obeys the symmetries and conservation laws of the physics it models: an oblique,
spinning, frictional collision of two unequal spheres turned by a rotation is the collision turned; seen from
a moving frame it is the collision carried along; with the spheres' labels swapped it is the same collision;
and without rolling resistance (an external torque on each sphere) it conserves linear and angular momentum.

Head-on and oblique impacts are checked against closed forms elsewhere (test_chung_ooi*.py); those lie in one
plane with one sphere spinning, where a wrong component of the relative velocity, of a lever arm or of a
torque cannot show. Both damping velocities are checked: the mid-step one (the default) and the one
predicted at the end of the step."""
import math

import numpy as np
import pytest
from dem_helpers import simulation, two_material_impact

A = (2.0e7, 0.3, 1500.0)     # a soft sphere (E, nu, rho)
B = (5.0e7, 0.25, 2500.0)    # a stiffer, denser one


def _rotation(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k @ k


def _collision(rot=np.eye(3), boost=(0.0, 0.0, 0.0), swap=False, prediction=0.0, rolling=0.1):
    """Sphere A (radius 10 mm) meets sphere B (7 mm) off-centre, both spinning about skew axes, friction 0.4
    (stick and slip), restitution 0.6; the set-up turned by ``rot``, every velocity plus ``boost``, the
    particles listed B first with ``swap``.  Returns {label: (x, v, w, mass, inertia)} after the contact."""
    sc, _, _ = two_material_impact(A, B, 0.01, 0.5, restitution=0.6, friction=0.4, on_wall=False,
                                   radius2=0.007, vt=0.3, spin=(40.0, -25.0, 15.0), rolling=rolling,
                                   steps_per_contact=300)
    a, b = sc["particles"]
    a["position"] = [0.002, -0.001, a["position"][2] + 1e-5]      # off-centre: an oblique normal
    a["velocity"] = [a["velocity"][0], 0.15, a["velocity"][2]]
    b["velocity"] = [b["velocity"][0], -0.1, b["velocity"][2]]
    b["angular_velocity"] = [-10.0, 30.0, 20.0]
    u = np.asarray(boost, float)
    for p in (a, b):
        p["label"] = "A" if p is a else "B"
        p["position"] = (rot @ np.array(p["position"], float)).tolist()
        p["velocity"] = (rot @ np.array(p["velocity"], float) + u).tolist()
        p["angular_velocity"] = (rot @ np.array(p.get("angular_velocity", [0.0, 0.0, 0.0]), float)).tolist()
    labels = ["B", "A"] if swap else ["A", "B"]
    sc["particles"] = [b, a] if swap else [a, b]
    for p in sc["particles"]:
        del p["label"]
    sc["duration"] *= 3
    _, sim = simulation(sc)
    sim.damping_prediction = prediction
    contact = False
    for _ in range(5000):
        sim.run_steps(10)
        if np.any(sim.pair_overlap > 0.0):
            contact = True
        elif contact:
            break
    assert contact and not np.any(sim.pair_overlap > 0.0), "the spheres must have met and parted"
    inertia = 0.4 * sim.mass * sim.radius ** 2
    return {lab: (sim.x[k].copy(), sim.v[k].copy(), sim.w[k].copy(), float(sim.mass[k]), float(inertia[k]))
            for k, lab in enumerate(labels)}


@pytest.fixture(scope="module", params=[0.0, 1.0], ids=["mid-step damping", "predicted damping"])
def reference(request):
    return request.param, _collision(prediction=request.param)


def test_the_collision_is_no_trivial_one(reference):
    """Both spheres leave with changed velocities and spins in all three components."""
    _, ref = reference
    (_, va, wa, _, _), (_, vb, wb, _, _) = ref["A"], ref["B"]
    assert np.all(np.abs(wa - [40.0, -25.0, 15.0]) > 0.1) and np.all(np.abs(wb - [-10.0, 30.0, 20.0]) > 0.1)
    assert abs(va[1] - 0.15) > 1e-3 and abs(vb[1] + 0.1) > 1e-3 and va[2] > vb[2]


@pytest.mark.parametrize("axis, angle", [((1.0, 2.0, 3.0), 0.7), ((1.0, -1.0, 0.2), 3.0)])
def test_a_rotated_collision_is_the_collision_rotated(reference, axis, angle):
    prediction, ref = reference
    rot = _rotation(axis, angle)
    got = _collision(rot, prediction=prediction)
    for lab in ("A", "B"):
        x, v, w = got[lab][:3]
        x0, v0, w0 = ref[lab][:3]
        assert np.allclose(v, rot @ v0, rtol=0.0, atol=1e-9 * np.linalg.norm(v0)), lab
        assert np.allclose(w, rot @ w0, rtol=0.0, atol=1e-9 * np.linalg.norm(w0)), lab
        assert np.allclose(x, rot @ x0, rtol=0.0, atol=1e-9 * np.linalg.norm(x0)), lab


def test_a_collision_seen_from_a_moving_frame_is_carried_along(reference):
    """Every velocity plus u (a frame moving at -u): the velocities come out plus u, the spins unchanged, and
    the positions moved by u t (compared with their centre of mass, which moves at the same speed)."""
    prediction, ref = reference
    u = np.array([0.2, -0.15, 0.1])
    got = _collision(boost=u, prediction=prediction)
    for lab in ("A", "B"):
        v, w = got[lab][1:3]
        v0, w0 = ref[lab][1:3]
        assert np.allclose(v - u, v0, rtol=0.0, atol=1e-9 * np.linalg.norm(v0)), lab
        assert np.allclose(w, w0, rtol=0.0, atol=1e-9 * np.linalg.norm(w0)), lab
    sep, sep0 = got["A"][0] - got["B"][0], ref["A"][0] - ref["B"][0]
    assert np.allclose(sep, sep0, rtol=0.0, atol=1e-9 * np.linalg.norm(sep0))


def test_swapping_the_labels_gives_the_same_collision(reference):
    prediction, ref = reference
    got = _collision(swap=True, prediction=prediction)
    for lab in ("A", "B"):
        for q, q0 in zip(got[lab][:3], ref[lab][:3]):
            assert np.allclose(q, q0, rtol=0.0, atol=1e-9 * max(np.linalg.norm(q0), 1e-12)), lab


@pytest.mark.parametrize("prediction", [0.0, 1.0])
def test_without_rolling_resistance_momentum_and_angular_momentum_are_conserved(prediction):
    """The contact's forces are equal and opposite and act at one point, so the pair's linear momentum and its
    angular momentum about the origin (orbital plus spin) are what they were before, to round-off."""
    before = _collision(prediction=prediction, rolling=0.0)    # the state after; the state before from the set-up
    sc, _, _ = two_material_impact(A, B, 0.01, 0.5, restitution=0.6, friction=0.4, on_wall=False, radius2=0.007,
                                   vt=0.3, spin=(40.0, -25.0, 15.0), steps_per_contact=300)
    a, b = sc["particles"]
    x_a = np.array([0.002, -0.001, a["position"][2] + 1e-5])
    x_b = np.array(b["position"], float)
    v_a = np.array([a["velocity"][0], 0.15, a["velocity"][2]])
    v_b = np.array([b["velocity"][0], -0.1, b["velocity"][2]])
    w_a, w_b = np.array([40.0, -25.0, 15.0]), np.array([-10.0, 30.0, 20.0])
    (xa, va, wa, ma, ia), (xb, vb, wb, mb, ib) = before["A"], before["B"]
    p0 = ma * v_a + mb * v_b
    L0 = np.cross(x_a, ma * v_a) + np.cross(x_b, mb * v_b) + ia * w_a + ib * w_b
    p1 = ma * va + mb * vb
    L1 = np.cross(xa, ma * va) + np.cross(xb, mb * vb) + ia * wa + ib * wb
    assert np.allclose(p1, p0, rtol=0.0, atol=1e-12 * np.linalg.norm(p0))
    assert np.allclose(L1, L0, rtol=0.0, atol=1e-9 * np.linalg.norm(L0))
    assert not np.allclose(wa, w_a, rtol=0.01)        # the spins did change: friction acted


def test_spheres_with_coincident_centres_exert_no_force():
    """Two centres at one point have no contact normal: the pair is skipped (no force, no NaN). A scenario
    cannot start so (its overlap is refused), so the spheres are put there in a running simulation, at rest."""
    sc, _, _ = two_material_impact(A, B, 0.01, 0.5, on_wall=False, radius2=0.007, steps_per_contact=300)
    for p in sc["particles"]:
        p["velocity"] = [0.0, 0.0, 0.0]
    sc["particles"][1]["position"] = [0.0, 0.0, -0.05]       # apart: no force on either
    _, sim = simulation(sc)
    sim.run_steps(1)
    sim.x[1] = sim.x[0]
    v0 = sim.v.copy()
    sim.run_steps(5)
    assert np.all(np.isfinite(sim.x)) and np.all(np.isfinite(sim.v)) and np.all(np.isfinite(sim.w))
    assert sim.pair_i.size == 1                               # the pair is in the neighbour list
    assert np.array_equal(sim.v, v0) and not np.any(sim.pair_overlap > 0.0)
