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
