"""Progress of a long run: a bar on a terminal (tqdm) and, on any stream, a log line now and then.

The time loop (:func:`dem.runner.run_loop`) calls a :class:`RunProgress` after each of its observations;
the progress only reads the simulation's step and time, so it cannot change a result.
"""
from __future__ import annotations

import logging
import time

LOG = logging.getLogger("dem.progress")


class RunProgress:
    """Steps done, simulated time and wall time of one run.

    ``what`` names the run in the bar and the log (for example ``drop pb03-...-s1``); ``total_steps``
    is the planned number of steps (None where a stop rule ends the run: the bar then counts).  On a
    terminal tqdm draws a bar (``disable=None``: none when stderr is a file, as in a job's log); every
    ``log_every_s`` seconds of wall time, and at :meth:`close`, one line goes to the ``dem.progress``
    logger, which Snakemake jobs write to their log.
    """

    def __init__(self, what: str, total_steps: int | None = None, log_every_s: float = 30.0, bar: bool = True):
        self.what, self.total_steps, self.log_every_s = what, total_steps, float(log_every_s)
        self.t0 = self.t_logged = time.perf_counter()
        self.step, self.time = 0, 0.0
        self.bar = None
        if bar:
            from tqdm import tqdm
            self.bar = tqdm(total=total_steps, desc=what, unit="step", disable=None, leave=False,
                            mininterval=0.5, dynamic_ncols=True)

    def __call__(self, sim) -> None:
        """Note the simulation's step and time (called by the time loop)."""
        self.step, self.time = int(sim.step), float(sim.time)
        if self.bar is not None and not self.bar.disable:
            self.bar.update(self.step - self.bar.n)
            self.bar.set_postfix_str(f"t = {self.time * 1e3:.3f} ms", refresh=False)
        now = time.perf_counter()
        if now - self.t_logged >= self.log_every_s:
            self.t_logged = now
            of = f"/{self.total_steps}" if self.total_steps else ""
            LOG.info("%s: step %d%s, simulated %.4g s, %.0f s wall", self.what, self.step, of, self.time,
                     now - self.t0)

    def close(self, outcome: str = "") -> None:
        """End the bar and log the run's last line (``outcome``: what it found, e.g. its peak force)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        LOG.info("%s: %d steps, simulated %.4g s, %.1f s wall%s", self.what, self.step, self.time,
                 time.perf_counter() - self.t0, f"; {outcome}" if outcome else "")
