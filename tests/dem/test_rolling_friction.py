"""EDEM's constant directional rolling-friction torque, capped (ours) and uncapped (EDEM as documented),
on a sphere spinning about the vertical on a plate: the closed-form spin-down, then rest or chatter."""
import math

import numpy as np
import pytest
from dem_helpers import simulation

from dem.contact_laws import rolling_friction_torque

R, RHO, MU_R, W0, G = 1.0e-3, 1000.0, 0.3, 60.0, 9.81
MASS = 4.0 / 3.0 * math.pi * R ** 3 * RHO
INERTIA = 0.4 * MASS * R ** 2


def spinning_sphere(capped, dt=2e-7):
    inter = {"materials": ["ball", "plate"], "restitution": 0.1, "static_friction": 0.5,
             "rolling_friction": MU_R}
    if not capped:
        inter["rolling_torque_cap"] = False
    return {"time_step": dt, "duration": 1e-3, "gravity": [0, 0, -G], "output_interval": 1e-3,
            "materials": {"ball": {"density": RHO, "youngs_modulus": 1e7, "poisson": 0.3},
                          "plate": {"density": 7800.0, "youngs_modulus": 1e7, "poisson": 0.3}},
            "interactions": [inter],
            "particles": [{"position": [0, 0, R * (1 - 1e-4)], "radius": R, "material": "ball",
                           "angular_velocity": [0, 0, W0]}],
            "walls": [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "plate"}]}


def test_kernel_cap_and_no_cap():
    big = rolling_friction_torque(0.0, 0.0, 1e-3, 0.5, 1.0, 1e-3, 1e-12, 1e-6)   # capped at I|w|/dt
    assert big[2] == pytest.approx(-1e-12 * 1e-3 / 1e-6, rel=1e-12)
    free = rolling_friction_torque(0.0, 0.0, 1e-3, 0.5, 1.0, 1e-3, 1e-12, 0.0)   # dt 0: uncapped
    assert free[2] == pytest.approx(-0.5 * 1.0 * 1e-3, rel=1e-12)


@pytest.mark.parametrize("capped", [True, False], ids=["capped", "uncapped"])
def test_spin_down_at_the_closed_form_rate(capped):
    """Settled under gravity (F_n = m g), the torque mu_r m g R' slows the spin linearly:
    w(t) = w0 - mu_r m g R' t / I, R' = R - overlap / 2 (the lever arm)."""
    _, sim = simulation(spinning_sphere(capped))
    sim.run_steps(15000)                     # settle on the plate (3 ms; the spin stops after 8 ms)
    w1, t1 = sim.w[0, 2], sim.time
    sim.run_steps(10000)
    fn = sim.wall_fn[0, 0]
    lever = R - 0.5 * sim.wall_overlap[0, 0]
    assert fn == pytest.approx(MASS * G, rel=1e-3)
    rate = (w1 - sim.w[0, 2]) / (sim.time - t1)
    assert rate == pytest.approx(MU_R * MASS * G * lever / INERTIA, rel=2e-3)


def test_at_rest_capped_stops_uncapped_chatters():
    """After the spin has stopped, the capped torque keeps it at 0; EDEM's uncapped constant torque
    never lets it rest: the spin chatters within the torque's impulse per step over I."""
    t_stop = INERTIA * W0 / (MU_R * MASS * G * R)
    out = {}
    for capped in (True, False):
        _, sim = simulation(spinning_sphere(capped))
        sim.run_steps(int(1.3 * t_stop / sim.dt))
        seen = []
        for _ in range(20):
            sim.run_steps(1)
            seen.append(sim.w[0, 2])
        out[capped] = np.array(seen)
    assert np.all(np.abs(out[True]) < 1e-9 * W0)
    kick = MU_R * MASS * G * R * 2e-7 / INERTIA
    assert 0.0 < np.max(np.abs(out[False])) <= kick * (1 + 1e-6)
    assert np.count_nonzero(out[False]) == out[False].size      # never at rest


def test_rolling_torque_cap_must_be_a_boolean():
    from dem.errors import ScenarioError
    sc = spinning_sphere(True)
    sc["interactions"][0]["rolling_torque_cap"] = "off"
    with pytest.raises(ScenarioError, match=r"interactions\[0\].rolling_torque_cap: expected true or false"):
        simulation(sc)
