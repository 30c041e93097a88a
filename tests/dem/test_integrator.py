"""The integrator's kernels against the velocity-Verlet step written out by hand (integrator.py's docstring):
opening half kick, drift, the damping velocities vp = v + p F dt/(2m) and wp = w + p T dt/(2I) for a
prediction share p (``Simulation.damping_prediction``: 0 the mid-step velocity, 1 the end of the step), and the
force reset to m g for free spheres and to 0 for fixed ones (inverse mass 0)."""
import numpy as np
import pytest

from dem.integrator import kick_drift_predict, predict_velocities, reset_forces

DT = 3.0e-6
GRAVITY = np.array([0.3, -1.1, -9.81])


def _state(seed=3):
    """Four spheres: two light ones, a heavy one (5 kg: inverse mass below 1) and a fixed one (the last), with
    forces and torques on every component, none zero."""
    rng = np.random.default_rng(seed)
    n = 4
    mass = np.array([2.0e-5, 7.0e-4, 5.0, 3.0e-3])
    inertia = np.array([1.0e-12, 4.0e-10, 0.02, 5.0e-9])
    inv_mass = 1.0 / mass
    inv_inertia = 1.0 / inertia
    inv_mass[3] = 0.0      # fixed: prescribed velocity
    inv_inertia[3] = 0.0
    x = rng.uniform(-0.05, 0.05, (n, 3))
    v = rng.uniform(-2.0, 2.0, (n, 3))
    w = rng.uniform(-300.0, 300.0, (n, 3))
    force = rng.uniform(0.5, 3.0, (n, 3)) * rng.choice([-1.0, 1.0], (n, 3)) * mass[:, None] * 1e3
    torque = rng.uniform(0.5, 3.0, (n, 3)) * rng.choice([-1.0, 1.0], (n, 3)) * inertia[:, None] * 1e5
    return x, v, w, force, torque, mass, inv_mass, inv_inertia


@pytest.mark.parametrize("prediction", [0.0, 0.5, 1.0])
def test_kick_drift_predict_is_the_half_kick_the_drift_and_the_damping_velocity(prediction):
    x, v, w, force, torque, mass, inv_mass, inv_inertia = _state()
    x0, v0, w0, f0, t0 = x.copy(), v.copy(), w.copy(), force.copy(), torque.copy()
    vp, wp = np.full_like(v, np.nan), np.full_like(w, np.nan)
    kick_drift_predict(x, v, w, vp, wp, force, torque, np.zeros(len(x)), inv_mass, inv_inertia, mass, GRAVITY, DT,
                       prediction)

    v_half = v0 + f0 * (inv_mass * DT / 2)[:, None]
    w_half = w0 + t0 * (inv_inertia * DT / 2)[:, None]
    np.testing.assert_allclose(v, v_half, rtol=1e-15, atol=0)
    np.testing.assert_allclose(w, w_half, rtol=1e-15, atol=0)
    np.testing.assert_allclose(x, x0 + v_half * DT, rtol=1e-15, atol=0)
    np.testing.assert_allclose(vp, v_half + prediction * f0 * (inv_mass * DT / 2)[:, None], rtol=1e-15, atol=0)
    np.testing.assert_allclose(wp, w_half + prediction * t0 * (inv_inertia * DT / 2)[:, None], rtol=1e-15, atol=0)
    # the fixed sphere keeps its velocities, and so do its damping velocities
    np.testing.assert_array_equal(v[3], v0[3])
    np.testing.assert_array_equal(vp[3], v0[3])
    np.testing.assert_array_equal(wp[3], w0[3])
    # the new step's force starts at m g (0 on the fixed sphere), the torque at 0
    expected = mass[:, None] * GRAVITY
    expected[3] = 0.0
    np.testing.assert_allclose(force, expected, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(torque, 0.0)


def test_a_full_prediction_is_the_end_of_step_velocity_of_a_constant_force():
    """With p = 1 and the force unchanged over the step, vp is where the closing half kick takes v:
    v0 + F dt / m."""
    x, v, w, force, torque, mass, inv_mass, inv_inertia = _state(seed=5)
    v0, f0 = v.copy(), force.copy()
    vp, wp = np.empty_like(v), np.empty_like(w)
    kick_drift_predict(x, v, w, vp, wp, force, torque, np.zeros(len(x)), inv_mass, inv_inertia, mass, GRAVITY, DT, 1.0)
    np.testing.assert_allclose(vp[:3], v0[:3] + f0[:3] * (inv_mass[:3] * DT)[:, None], rtol=1e-14, atol=0)


@pytest.mark.parametrize("half_dt", [0.0, 0.5 * DT])
def test_predict_velocities_adds_half_a_kick(half_dt):
    x, v, w, force, torque, mass, inv_mass, inv_inertia = _state(seed=7)
    vp, wp = np.full_like(v, np.nan), np.full_like(w, np.nan)
    predict_velocities(v, w, vp, wp, force, torque, inv_mass, inv_inertia, half_dt)
    np.testing.assert_allclose(vp, v + force * (inv_mass * half_dt)[:, None], rtol=1e-15, atol=0)
    np.testing.assert_allclose(wp, w + torque * (inv_inertia * half_dt)[:, None], rtol=1e-15, atol=0)
    if half_dt > 0:
        assert np.all(np.abs(vp[:3] - v[:3]) > 0) and np.all(np.abs(wp[:3] - w[:3]) > 0)


def test_reset_forces_gives_weight_to_free_spheres_only():
    x, v, w, force, torque, mass, inv_mass, inv_inertia = _state(seed=9)
    rolling = np.ones(len(x))
    reset_forces(force, torque, rolling, mass, inv_mass, GRAVITY)
    np.testing.assert_array_equal(rolling, 0.0)
    expected = mass[:, None] * GRAVITY
    expected[3] = 0.0
    np.testing.assert_allclose(force, expected, rtol=1e-15, atol=0)
    assert np.all(force[2] != 0.0)   # the 5 kg sphere (inverse mass 0.2) is free
    np.testing.assert_array_equal(torque, 0.0)


def test_the_implicit_rolling_resistance_slows_the_spin_along_itself_by_its_impulse():
    """rolling_resisted_spin: a skew spin (every component different) loses |w| by the impulse R dt/(2I) along
    its own direction; an impulse above |w| stops it (it does not reverse); none leaves it as it is."""
    from dem.integrator import rolling_resisted_spin
    w = np.array([30.0, -40.0, 120.0])          # |w| = 130
    out = np.array(rolling_resisted_spin(*w, 13.0))
    np.testing.assert_allclose(out, w * (1.0 - 13.0 / 130.0), rtol=1e-15, atol=0)
    assert np.linalg.norm(out) == pytest.approx(117.0, rel=1e-15)
    assert rolling_resisted_spin(*w, 130.0) == (0.0, 0.0, 0.0)
    assert rolling_resisted_spin(*w, 131.0) == (0.0, 0.0, 0.0)
    assert rolling_resisted_spin(*w, 0.0) == tuple(w)
    assert rolling_resisted_spin(0.0, 0.0, -5.0, 2.0) == (0.0, 0.0, -3.0)


def test_the_half_kick_applies_each_sphere_s_own_rolling_resistance_to_its_own_spin():
    """kick_drift_predict with the implicit rolling resistance summed per sphere: each free sphere's spin after
    the half kick is its half-kicked spin slowed by its own impulse R dt/(2I) along itself, the resistance is
    then cleared; a sphere with none, and the fixed one, are the plain half kick."""
    x, v, w, force, torque, mass, inv_mass, inv_inertia = _state()
    w0, t0 = w.copy(), torque.copy()
    w_half = w0 + t0 * (inv_inertia * DT / 2)[:, None]
    speed = np.linalg.norm(w_half, axis=1)
    # impulses of a quarter and a half of the half-kicked spin on spheres 0 and 2, none on 1, some on the fixed 3
    resistance = np.array([0.25 * speed[0] / (inv_inertia[0] * DT / 2), 0.0,
                           0.5 * speed[2] / (inv_inertia[2] * DT / 2), 1.0])
    vp, wp = np.empty_like(v), np.empty_like(w)
    kick_drift_predict(x, v, w, vp, wp, force, torque, resistance, inv_mass, inv_inertia, mass, GRAVITY, DT, 0.0)
    np.testing.assert_allclose(w[0], 0.75 * w_half[0], rtol=1e-12, atol=0)
    np.testing.assert_allclose(w[2], 0.5 * w_half[2], rtol=1e-12, atol=0)
    np.testing.assert_allclose(w[1], w_half[1], rtol=1e-15, atol=0)
    np.testing.assert_array_equal(w[3], w0[3])
    np.testing.assert_array_equal(resistance, 0.0)
    np.testing.assert_allclose(wp, w, rtol=1e-15, atol=0)
