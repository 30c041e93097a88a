"""The one time loop (dem.runner.run_loop): probes are observed exactly at the steps they ask for, a stop
rule ends the run there, a free fall follows the closed form at every observed step, and a failed step
ends the run with a BlowUpError."""
import pytest

from dem.errors import BlowUpError
from dem.runner import Probe, run_loop
from dem_helpers import base_scenario, simulation


class Every(Probe):
    def __init__(self, every, stop_at=None):
        self.every, self.stop_at, self.seen = every, stop_at, []
        self.next_step = every

    def observe(self, sim):
        self.seen.append((sim.step, float(sim.x[0, 2]), float(sim.v[0, 2])))
        self.next_step += self.every
        return self.stop_at is not None and sim.step >= self.stop_at


def test_probes_are_observed_at_their_steps_and_a_stop_rule_ends_the_run():
    g = 9.81
    sc, sim = simulation(base_scenario(gravity=[0.0, 0.0, -g], time_step=1e-4, output_interval=1e-3), check_time_step=False)  # one sphere: nothing to touch
    a, b = Every(7, stop_at=70), Every(10)
    run_loop(sim, [a, b], sc)
    assert [s for s, *_ in a.seen] == list(range(7, 71, 7))
    assert [s for s, *_ in b.seen] == list(range(10, 71, 10))     # stopped with a at step 70
    assert sim.step == 70
    for step, z, vz in a.seen:         # velocity Verlet is exact for a constant force
        t = step * 1e-4
        assert vz == pytest.approx(-g * t, rel=1e-12)
        assert z == pytest.approx(-0.5 * g * t * t, rel=1e-9, abs=1e-15)


def test_a_probe_asking_for_the_past_is_an_error():
    class Stuck(Probe):
        next_step = 5

        def observe(self, sim):
            self.next_step = 1
            return False

    sc, sim = simulation(base_scenario())
    with pytest.raises(RuntimeError, match="in the past"):
        run_loop(sim, [Stuck()], sc)


def test_a_failed_step_ends_the_run_with_a_message():
    # a particle crossing more than its radius in one step
    sc, sim = simulation(base_scenario(particles=[{"position": [0.0, 0.0, 0.0], "radius": 0.01, "material": "a",
                                                   "velocity": [0.0, 0.0, 1.0e6]}]), check_time_step=False)
    with pytest.raises(BlowUpError, match="run unstable at step"):
        run_loop(sim, [Every(10, stop_at=100)], sc)


def test_progress_sees_every_observation_and_logs_the_runs_last_line(caplog):
    """The progress callback is told the state after each observation (the probes' steps, no others),
    and RunProgress's log names the run, its steps and the outcome; on a stream that is no terminal
    (pytest's) tqdm draws nothing."""
    import logging

    from dem.progress import RunProgress

    sc, sim = simulation(base_scenario(gravity=[0.0, 0.0, -9.81], time_step=1e-4, output_interval=1e-3),
                         check_time_step=False)
    told = []
    run_loop(sim, [Every(7, stop_at=35)], sc, progress=lambda s: told.append((s.step, s.time)))
    assert told == [(k, pytest.approx(k * 1e-4, rel=1e-12)) for k in (7, 14, 21, 28, 35)]

    sc, sim = simulation(base_scenario(gravity=[0.0, 0.0, -9.81], time_step=1e-4, output_interval=1e-3),
                         check_time_step=False)
    with caplog.at_level(logging.INFO, logger="dem.progress"):
        progress = RunProgress("drop test", total_steps=None, log_every_s=0.0)
        assert progress.bar is None or progress.bar.disable
        run_loop(sim, [Every(20, stop_at=40)], sc, progress)
        progress.close("peak force 1.5 N")
    lines = [r.getMessage() for r in caplog.records if r.name == "dem.progress"]
    assert lines[0].startswith("drop test: step 20, simulated 0.002 s")
    assert lines[-1].startswith("drop test: 40 steps, simulated 0.004 s,") and lines[-1].endswith("; peak force 1.5 N")
    assert len(lines) == 3          # two observations (steps 20, 40) and the last line


def test_the_first_bad_particle_is_named_with_what_failed():
    """engine._first_bad, which names the particle of a failed step: the first one not finite, or moving more
    than its radius in one step (|v| dt > r), in particle order; none found: (not finite, -1)."""
    import numpy as np
    from dem.engine import STATUS_NOT_FINITE, STATUS_TOO_FAST, _first_bad
    n, r, dt = 6, 1e-3, 1e-3
    x, v, w = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    radius = np.full(n, r)
    v[2, 1] = 0.5            # |v| dt = 0.5 r: fine, though |v|^2 > r^2
    v[4, 0] = 2.0            # |v| dt = 2 r: too fast
    assert _first_bad(x, v, w, radius, dt) == (STATUS_TOO_FAST, 4)
    x[5, 2] = np.nan
    assert _first_bad(x, v, w, radius, dt) == (STATUS_TOO_FAST, 4)     # the first in order
    v[4, 0] = 0.0
    assert _first_bad(x, v, w, radius, dt) == (STATUS_NOT_FINITE, 5)
    x[5, 2] = 0.0
    assert _first_bad(x, v, w, radius, dt) == (STATUS_NOT_FINITE, -1)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_moving_wall_s_work_is_the_energy_it_gives(axis):
    """A plane wall moving at u along its normal (each axis in turn) strikes a sphere at rest (no gravity, e = 1):
    the sphere leaves at 2u, and the work the wall did on it (sim.work, the integral of F . u over the
    contact) is its kinetic energy, 2 m u^2."""
    import numpy as np
    from dem_helpers import base_scenario, simulation
    u, r = 0.2, 0.01
    normal = [0.0, 0.0, 0.0]
    normal[axis] = 1.0
    velocity = [0.0, 0.0, 0.0]
    velocity[axis] = u
    point = [0.0, 0.0, 0.0]
    point[axis] = -1.0001 * r
    sc, sim = simulation(base_scenario(walls=[{"name": "w", "point": point, "normal": normal, "velocity": velocity,
                                               "material": "b"}]))
    for _ in range(400):
        sim.run_steps(100)
        if sim.v[0, axis] > 1.9 * u and sim.wall_overlap[0, 0] == 0.0:
            break
    m = float(sim.mass[0])
    assert sim.v[0, axis] == pytest.approx(2 * u, rel=1e-3)
    assert float(sim.work[0]) == pytest.approx(0.5 * m * float(np.sum(sim.v[0] ** 2)), rel=1e-3)
    assert float(sim.work[0]) == pytest.approx(2 * m * u * u, rel=2e-3)
