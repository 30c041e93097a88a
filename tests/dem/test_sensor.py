"""Virtual Tekscan 5250 sensor against analytic cases."""
import numpy as np
import pytest

from potcal.model.sensor import SensorSpec, TEKSCAN_5250, peak_force_over_phases, read_sensor, sensel_loads


def records(samples, times):
    """Contact records from a list of (x, y, fn) arrays per sample."""
    counts = [len(s[2]) for s in samples]
    cat = lambda k: np.concatenate([np.asarray(s[k], float) for s in samples]) if samples else np.zeros(0)
    return {"time": np.asarray(times, float), "offsets": np.concatenate([[0], np.cumsum(counts)]),
            "x": cat(0), "y": cat(1), "normal_force": cat(2)}


def test_tekscan_grid():
    s = TEKSCAN_5250
    assert s.n_side == 44                                   # 3.2 sensels/cm^2 over 245.9 mm
    assert s.pitch == pytest.approx(0.2459 / 44)
    assert s.sensel_area == pytest.approx(3.123e-5, rel=1e-3)
    assert s.saturation == 0.179e6


def sensel_centres(k0, k1, spec):
    c = (np.arange(k0, k1) + 0.5) * spec.pitch - 0.5 * spec.side
    gx, gy = np.meshgrid(c, c, indexing="ij")
    return gx.ravel(), gy.ravel()


def test_uniform_load_reads_p_times_a():
    spec = TEKSCAN_5250
    x, y = sensel_centres(17, 27, spec)                     # a 10 x 10 block
    f_each = 0.5 * spec.saturation * spec.sensel_area       # half the range per sensel
    rec = records([(x, y, np.full(x.size, f_each))] * 3, [0.0, 0.005, 0.01])
    r = read_sensor(rec, scan_rate=100.0, phase=0.0, time_key="time")
    assert r.times.tolist() == [0.0, 0.01]
    assert r.force[0] == pytest.approx(100 * f_each, rel=1e-12)
    assert r.contact_area[0] == pytest.approx(100 * spec.sensel_area, rel=1e-12)
    assert r.mean_pressure[0] == pytest.approx(0.5 * spec.saturation, rel=1e-12)
    # several contacts in one sensel add up; contacts off the mat and tensile forces do not count
    g = sensel_loads([0.001, 0.002, 0.5, 0.0], [0.001, 0.0015, 0.0, 0.0], [1.0, 2.0, 5.0, -1.0], spec)
    assert g.sum() == pytest.approx(3.0) and np.count_nonzero(g) == 1


def test_saturation_clips_and_threshold_cuts():
    spec = SensorSpec(noise_threshold=5.0e3)
    x, y = sensel_centres(20, 22, spec)                     # 4 sensels
    a = spec.sensel_area
    fn = np.array([3.0 * spec.saturation * a, 0.5 * spec.saturation * a, 0.5 * 5.0e3 * a, 2.0 * 5.0e3 * a])
    r = read_sensor(records([(x, y, fn)], [0.0]), scan_rate=100.0, phase=0.0, spec=spec, time_key="time")
    assert r.force[0] == pytest.approx((spec.saturation + 0.5 * spec.saturation + 1.0e4) * a, rel=1e-12)
    assert r.n_saturated[0] == 1
    assert r.contact_area[0] == pytest.approx(3 * a)
    q = read_sensor(records([(x, y, fn)], [0.0]), 100.0, 0.0, SensorSpec(levels=255), "time")
    step = spec.saturation / 255
    expected = (255 + np.floor(0.5 * 255) + np.floor(2.5e3 / step) + np.floor(1.0e4 / step)) * step * a
    assert q.force[0] == pytest.approx(expected, rel=1e-12)


def triangle_pulse(duration=3e-3, peak=10.0, dt=1e-5, t0=0.02):
    """One contact at the mat centre with a triangular force pulse, stored every dt."""
    t = np.arange(0.0, 0.05 + dt / 2, dt)
    f = peak * np.clip(1.0 - np.abs(t - (t0 + duration / 2)) / (duration / 2), 0.0, None)
    samples = [(np.array([0.0]), np.array([0.0]), np.array([fi])) for fi in f]
    return records(samples, t), t0, duration, peak


def test_short_pulse_missed_or_under_read_by_phase():
    rec, t0, dur, peak = triangle_pulse()
    # a frame on the peak reads the peak (spec without saturation issues: 10 N on one sensel clips!)
    spec = SensorSpec(saturation=1e9)
    on_peak = (t0 + dur / 2) % 0.01
    assert read_sensor(rec, 100.0, on_peak, spec, "time").peak_force == pytest.approx(peak, rel=1e-9)
    # frames every 10 ms, none inside the 3 ms pulse: missed entirely
    miss = (t0 + dur + 2e-3) % 0.01
    assert read_sensor(rec, 100.0, miss, spec, "time").peak_force == 0.0
    # a frame 1 ms after the start: the triangle's value there (linear in time, exact)
    early = (t0 + 1e-3) % 0.01
    assert read_sensor(rec, 100.0, early, spec, "time").peak_force == pytest.approx(peak * 2 / 3, rel=1e-9)
    # over all phases the sensor never over-reads, and on average reads far less than the peak
    _, peaks = peak_force_over_phases(rec, 100.0, n_phases=50, spec=spec, time_key="time")
    assert peaks.max() <= peak * (1 + 1e-12)
    assert peaks.mean() == pytest.approx(peak * (dur / 2) / 0.01, rel=0.05)   # area of the triangle / period
    # and at a high scan rate the sensor follows the pulse
    assert read_sensor(rec, 1.0e5, 0.0, spec, "time").peak_force == pytest.approx(peak, rel=1e-9)
    # the real range clips this concentrated load at P_sat * A
    assert read_sensor(rec, 100.0, on_peak, TEKSCAN_5250, "time").peak_force == pytest.approx(
        TEKSCAN_5250.saturation * TEKSCAN_5250.sensel_area)


def test_reads_a_stored_drop(tmp_path_factory):
    """On a stored run: with no clipping and a scan at every stored sample, the sensor's force is the
    compressive part of the plate force at each sample."""
    from potcal.model.drop import PAPER_OPTIMUM, run_drop
    from pot_helpers import small_pot
    d, pot = small_pot(tmp_path_factory)
    res = run_drop(pot, dict(PAPER_OPTIMUM), 0.1, scale_bond_radius=True, rayleigh_fraction=0.05)
    c = res.plate_contacts
    spec = SensorSpec(saturation=1e12)
    dt_s = c["time"][1] - c["time"][0]
    r = read_sensor(c, 1.0 / dt_s, c["time"][0], spec, "time")
    off, fn = c["offsets"], c["normal_force"]
    compressive = np.array([np.clip(fn[off[s]:off[s + 1]], 0, None).sum() for s in range(len(c["time"]))])
    k = np.searchsorted(c["time"], r.times - 1e-12)
    np.testing.assert_allclose(r.force, compressive[k], rtol=1e-9, atol=1e-12)
    assert r.peak_force == pytest.approx(res.history["plate_force"].max(), rel=0.02)


def test_sensor_cli_reads_a_stored_run(tmp_path, capsys):
    import json
    from potcal.cli import main
    rec, t0, dur, peak = triangle_pulse(peak=1.0)
    rec["wall_names"] = np.array(["plate"])
    np.savez(tmp_path / "plate_contacts.npz", **rec)
    on_peak = (t0 + dur / 2) % 0.01
    assert main(["sensor", str(tmp_path), "--phase-ms", str(on_peak * 1e3), "--saturation-mpa", "1e3"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["sensor_peak_force_N"] == pytest.approx(1.0, rel=1e-9) and out["n_frames"] == 5
