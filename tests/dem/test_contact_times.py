"""The drop's contact start and end between steps (potcal.model.drop.PlateContactTimes): exact for spheres
moving at constant speed, second order for accelerating ones, the first sphere in and the last one out."""
import math

import numpy as np
import pytest

from potcal.model.drop import PlateContactTimes

R = 1.0e-3


def track(z_of_t, dt, t_end, radius=R):
    """Feed PlateContactTimes the heights z_of_t(t) (one array per time) every dt up to t_end."""
    t = 0.0
    z = np.atleast_1d(z_of_t(t))
    times = PlateContactTimes(z, np.full(z.shape, radius), t)
    while t < t_end:
        t += dt
        z = np.atleast_1d(z_of_t(t))
        times.observe(z, np.maximum(radius - z, 0.0), t)
    return times


def test_constant_speed_crossings_are_exact():
    # one sphere: down at 1 m/s from 0.5 mm above contact, back up at 0.5 m/s after 2 ms
    t_in, t_turn = 0.5e-3, 2.0e-3

    def z(t):
        down = R + 0.5e-3 - 1.0 * t
        return down if t <= t_turn else R + 0.5e-3 - t_turn + 0.5 * (t - t_turn)

    t_out = t_turn + (t_turn - t_in) / 0.5
    for dt in (7e-6, 3.3e-5, 1.1e-4):
        times = track(z, dt, 8e-3)
        assert times.first_contact == pytest.approx(t_in, abs=1e-12)
        assert times.last_release == pytest.approx(t_out, abs=1e-12)


def test_the_first_sphere_in_and_the_last_one_out():
    starts = np.array([0.3e-3, 0.1e-3, 0.2e-3])   # heights above contact at t = 0

    def z(t):
        return R + starts - 1.0 * t + np.where(t > 1e-3, 2.0 * (t - 1e-3), 0.0)

    times = track(z, 1e-5, 4e-3)
    assert times.first_contact == pytest.approx(0.1e-3, abs=1e-12)
    # each leaves when -starts + 1e-3 ... : z = R + s - t + 2 (t - 1e-3) = R  ->  t = 2e-3 - s
    assert times.last_release == pytest.approx(2e-3 - 0.1e-3, abs=1e-12)


def test_accelerating_spheres_converge_at_second_order():
    """A sphere under constant deceleration (a bounce on a soft floor): the linear interpolation of the
    overlap errs by at most a dt^2 / (8 v), O(dt^2), where the step's own time would err by up to dt."""
    v0, a = 1.0, 800.0    # m/s, m/s^2 upwards while in contact
    t_in = 0.2e-3
    t_out = t_in + 2.0 * v0 / a

    def z(t):
        if t <= t_in:
            return R + v0 * (t_in - t)
        s = t - t_in
        return R - v0 * s + 0.5 * a * s * s

    errors, onset_errors = [], []
    for dt in (4e-5, 2e-5, 1e-5):
        # an offset so that the crossings fall inside steps, not on them
        times = track(lambda t, dt=dt: z(t + 0.37 * dt), dt, 4e-3)
        errors.append(abs((times.last_release + 0.37 * dt) - t_out))
        onset_errors.append(abs((times.first_contact + 0.37 * dt) - t_in))
    # the linear interpolation of a parabola z(t) between two steps errs by at most a dt^2 / (8 |v|) in time
    for errs in (errors, onset_errors):
        for dt, err in zip((4e-5, 2e-5, 1e-5), errs):
            assert err <= a * dt * dt / (8.0 * v0) * (1.0 + 1e-6), (dt, err)
            assert err < 0.01 * dt


def test_nothing_touches_nothing_is_recorded():
    times = track(lambda t: R + 1e-3 + 0.0 * t, 1e-5, 1e-3)
    assert times.first_contact is None and times.last_release is None
    assert not math.isnan(times.t_before)
