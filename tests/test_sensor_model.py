"""potcal.model.sensor, function by function, on hand-made contact records (issue 38: its mutation run)."""
import numpy as np
import pytest

from dem.errors import ScenarioError
from potcal.model.sensor import (SensorReading, SensorSpec, TEKSCAN_5250, load_contacts, peak_force_over_phases,
                                 read_sensor, sensel_loads, sensor_response)


def records(samples, times, walls=None):
    counts = [len(s[2]) for s in samples]
    cat = lambda k: np.concatenate([np.asarray(s[k], float) for s in samples]) if samples else np.zeros(0)
    rec = {"time": np.asarray(times, float), "offsets": np.concatenate([[0], np.cumsum(counts)]).astype(int),
           "x": cat(0), "y": cat(1), "normal_force": cat(2)}
    if walls is not None:
        rec["wall"] = np.asarray(walls, int)
    return rec


# a small mat: 4 x 4 sensels of 1 cm (side 4 cm, 1 sensel per cm^2), range 100 Pa
SMALL = dict(side=0.04, sensels_per_cm2=1.0, saturation=100.0)


def centre(i, spec):
    return (i + 0.5) * spec.pitch - 0.5 * spec.side


def test_grid_of_a_small_mat():
    spec = SensorSpec(**SMALL)
    assert spec.n_side == 4 and spec.pitch == pytest.approx(0.01) and spec.sensel_area == pytest.approx(1e-4)
    # n_side rounds to the nearest whole number of sensels
    assert SensorSpec(side=0.046, sensels_per_cm2=1.0).n_side == 5
    assert SensorSpec(side=0.044, sensels_per_cm2=1.0).n_side == 4


@pytest.mark.parametrize("name", ["side", "sensels_per_cm2", "saturation"])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_validate_refuses_a_non_positive_size(name, value):
    with pytest.raises(ScenarioError, match=f"sensor: {name} must be positive"):
        SensorSpec(**{name: value}).validate()


def test_validate_thresholds_and_levels():
    SensorSpec(noise_threshold=0.0, levels=1).validate()       # the smallest allowed
    SensorSpec(levels=None).validate()
    with pytest.raises(ScenarioError, match="noise_threshold must be >= 0"):
        SensorSpec(noise_threshold=-1e-9).validate()
    with pytest.raises(ScenarioError, match="levels must be >= 1, got 0"):
        SensorSpec(levels=0).validate()
    with pytest.raises(ScenarioError, match="sensor: scan_rate must be positive, got 0"):
        read_sensor(records([], []), scan_rate=0.0, spec=SensorSpec(**SMALL))
    with pytest.raises(ScenarioError, match="levels"):
        read_sensor(records([], []), spec=SensorSpec(levels=0))   # read_sensor validates its spec


def test_sensel_loads_edges_and_orientation():
    # sizes exact in binary: 4 x 4 sensels of 15.625 mm about (0.5, -0.25)
    spec = SensorSpec(side=0.0625, sensels_per_cm2=0.4096, centre_x=0.5, centre_y=-0.25)
    assert spec.n_side == 4 and spec.pitch == 0.015625
    # the mat's lower edge is inside (sensel 0), the upper edge outside; x picks the row, y the column
    x = np.array([0.46875, 0.53125, 0.52, 0.46874, 0.5, 0.5])
    y = np.array([-0.28125, -0.25, -0.26, -0.25, -0.21875, -0.21876])
    g = sensel_loads(x, y, np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0]), spec)
    expected = np.zeros((4, 4))
    expected[0, 0] = 1.0
    expected[3, 1] = 4.0
    expected[2, 3] = 32.0
    np.testing.assert_array_equal(g, expected)
    assert sensel_loads([], [], [], spec).shape == (4, 4)
    # compressive force only, and contacts in one sensel add up
    g = sensel_loads([0.5, 0.5001], [-0.25, -0.25], [3.0, -5.0], spec)
    assert g[2, 2] == 3.0 and g.sum() == 3.0
    g = sensel_loads([0.5, 0.5001], [-0.25, -0.25], [3.0, 5.0], spec)
    assert g[2, 2] == 8.0


def test_sensor_response_clips_quantises_and_thresholds():
    spec = SensorSpec(**SMALL)
    np.testing.assert_array_equal(sensor_response(np.array([-5.0, 0.0, 30.0, 100.0, 250.0]), spec),
                                  [0.0, 0.0, 30.0, 100.0, 100.0])
    q = SensorSpec(**SMALL, levels=4)                        # steps of 25 Pa, floored
    np.testing.assert_allclose(sensor_response(np.array([24.9, 25.0, 49.0, 75.0, 99.0, 180.0]), q),
                               [0.0, 25.0, 25.0, 75.0, 75.0, 100.0])
    # a reading below the threshold is zero, one at it is kept; the threshold acts after quantising
    t = SensorSpec(**SMALL, noise_threshold=30.0)
    np.testing.assert_array_equal(sensor_response(np.array([29.9, 30.0, 40.0]), t), [0.0, 30.0, 40.0])
    tq = SensorSpec(**SMALL, levels=4, noise_threshold=30.0)
    np.testing.assert_array_equal(sensor_response(np.array([40.0, 60.0]), tq), [0.0, 50.0])


def test_load_contacts_from_a_folder_an_npz_or_a_dict(tmp_path):
    rec = records([([0.0], [0.0], [1.0])], [0.0])
    assert load_contacts(rec) is rec
    (tmp_path / "w").mkdir()
    np.savez(tmp_path / "w" / "wall_contacts.npz", **rec)
    assert load_contacts(tmp_path / "w")["normal_force"].tolist() == [1.0]
    (tmp_path / "p").mkdir()
    np.savez(tmp_path / "p" / "wall_contacts.npz", **rec)
    np.savez(tmp_path / "p" / "plate_contacts.npz", **{**rec, "normal_force": np.array([2.0])})
    assert load_contacts(tmp_path / "p")["normal_force"].tolist() == [2.0]     # the plate's first
    assert load_contacts(str(tmp_path / "p" / "wall_contacts.npz"))["normal_force"].tolist() == [1.0]
    (tmp_path / "none").mkdir()
    with pytest.raises(ScenarioError, match="no plate_contacts.npz or wall_contacts.npz in this folder"):
        load_contacts(tmp_path / "none")
    (tmp_path / "bad.npz").write_text("not an npz")
    with pytest.raises(ScenarioError, match="bad.npz: cannot read contact records"):
        load_contacts(tmp_path / "bad.npz")
    with pytest.raises(ScenarioError, match="cannot read contact records"):
        load_contacts(tmp_path / "missing.npz")


def test_frames_interpolate_between_samples():
    spec = SensorSpec(**SMALL)
    a = spec.sensel_area
    c = centre(1, spec)
    # 40 Pa at t=0, 80 Pa at t=0.1, nothing at t=0.2 (the sample's contact list is empty)
    rec = records([([c], [c], [40 * a]), ([c], [c], [80 * a]), ([], [], [])], [0.0, 0.1, 0.2])
    r = read_sensor(rec, scan_rate=20.0, phase=0.025, spec=spec, time_key="time")
    np.testing.assert_allclose(r.times, [0.025, 0.075, 0.125, 0.175])
    np.testing.assert_allclose(r.force, np.array([50.0, 70.0, 60.0, 20.0]) * a, rtol=1e-12)
    np.testing.assert_allclose(r.peak_pressure, [50.0, 70.0, 60.0, 20.0], rtol=1e-12)
    np.testing.assert_allclose(r.contact_area, [a, a, a, a])
    np.testing.assert_allclose(r.mean_pressure, [50.0, 70.0, 60.0, 20.0], rtol=1e-12)
    assert r.n_saturated.tolist() == [0, 0, 0, 0] and r.frames is None
    assert (r.scan_rate, r.phase, r.spec) == (20.0, 0.025, spec)
    # frames on the samples themselves, the last one included; a phase before the first sample
    r = read_sensor(rec, scan_rate=10.0, phase=-0.3, spec=spec, time_key="time")
    np.testing.assert_allclose(r.times, [0.0, 0.1, 0.2], atol=1e-12)
    np.testing.assert_allclose(r.force, np.array([40.0, 80.0, 0.0]) * a, rtol=1e-9)
    assert r.mean_pressure[2] == 0.0 and r.contact_area[2] == 0.0


def test_repeated_sample_times_and_time_keys():
    spec = SensorSpec(**SMALL)
    a = spec.sensel_area
    c = centre(2, spec)
    # two samples at one time: the later one is read, no interpolation by a zero interval
    rec = records([([c], [c], [10 * a]), ([c], [c], [30 * a]), ([c], [c], [30 * a])], [0.0, 0.1, 0.1])
    r = read_sensor(rec, scan_rate=10.0, phase=0.0, spec=spec, time_key="time")
    np.testing.assert_allclose(r.force, np.array([10.0, 30.0]) * a, rtol=1e-12)
    # time_fall is used where present, 'time' otherwise
    rec2 = {**records([([c], [c], [10 * a]), ([c], [c], [30 * a])], [0.0, 0.1]),
            "time_fall": np.array([1.0, 1.1])}
    r = read_sensor(rec2, scan_rate=10.0, phase=0.0, spec=spec)
    np.testing.assert_allclose(r.times, [1.0, 1.1])
    r = read_sensor(records([([c], [c], [10 * a])], [0.5]), scan_rate=10.0, phase=0.0, spec=spec)
    np.testing.assert_allclose(r.times, [0.5])


def test_saturated_sensels_are_counted_and_frames_kept():
    spec = SensorSpec(**SMALL)
    a = spec.sensel_area
    x = [centre(0, spec), centre(1, spec), centre(2, spec)]
    rec = records([(x, [centre(0, spec)] * 3, [150 * a, 100 * a, 99.9 * a])], [0.0])
    r = read_sensor(rec, scan_rate=10.0, phase=0.0, spec=spec, time_key="time", keep_frames=True)
    assert r.n_saturated.tolist() == [2]
    assert r.force[0] == pytest.approx(299.9 * a) and r.peak_pressure[0] == 100.0
    assert r.mean_pressure[0] == pytest.approx(299.9 / 3)
    assert r.frames.shape == (1, 4, 4) and r.frames[0, 0, 0] == 100.0 and r.frames[0, 2, 0] == pytest.approx(99.9)


def test_one_wall_of_a_multi_wall_record():
    spec = SensorSpec(**SMALL)
    a = spec.sensel_area
    c = centre(0, spec)
    rec = records([([c, c], [c, c], [10 * a, 20 * a]), ([c, c, c], [c, c, c], [1 * a, 2 * a, 4 * a])],
                  [0.0, 0.1], walls=[0, 1, 1, 0, 1])
    np.testing.assert_allclose(read_sensor(rec, 10.0, 0.0, spec, "time", wall=1).force, np.array([20.0, 5.0]) * a)
    np.testing.assert_allclose(read_sensor(rec, 10.0, 0.0, spec, "time", wall=0).force, np.array([10.0, 2.0]) * a)
    np.testing.assert_allclose(read_sensor(rec, 10.0, 0.0, spec, "time").force, np.array([30.0, 7.0]) * a)


def test_no_samples_no_frames_and_the_summary():
    spec = SensorSpec(**SMALL)
    r = read_sensor(records([], []), scan_rate=10.0, spec=spec, time_key="time")
    assert r.times.size == 0 and r.n_saturated.dtype.kind == "i" and r.peak_force == 0.0
    assert (r.spec, r.scan_rate, r.phase) == (spec, 10.0, 0.0)
    assert r.summary() == {"sensor_peak_force_N": 0.0, "sensor_peak_time_s": None,
                           "sensor_contact_area_mm2_at_peak": None, "sensor_mean_pressure_kPa_at_peak": None,
                           "sensor_saturated_sensels_max": 0, "scan_rate_Hz": 10.0, "phase_s": 0.0, "n_frames": 0}
    r = SensorReading(np.array([0.0, 0.1, 0.2]), np.array([1.0, 3.0, 2.0]), np.array([1e-6, 2e-6, 3e-6]),
                      np.array([1e3, 2e3, 4e3]), np.zeros(3), np.array([0, 5, 1]), spec, 10.0, 0.05)
    assert r.summary() == {"sensor_peak_force_N": 3.0, "sensor_peak_time_s": 0.1,
                           "sensor_contact_area_mm2_at_peak": pytest.approx(2.0),
                           "sensor_mean_pressure_kPa_at_peak": pytest.approx(2.0), "sensor_saturated_sensels_max": 5,
                           "scan_rate_Hz": 10.0, "phase_s": 0.05, "n_frames": 3}


def test_peak_force_over_phases_reads_each_phase():
    spec = SensorSpec(**SMALL)
    a = spec.sensel_area
    c = centre(0, spec)
    t = np.arange(0.0, 0.2001, 0.01)
    rec = records([([c], [c], [f * a]) for f in 100 * t], t)      # a ramp, 0 to 20 Pa
    phases, peaks = peak_force_over_phases(rec, scan_rate=10.0, n_phases=4, spec=spec, time_key="time")
    np.testing.assert_allclose(phases, [0.0, 0.025, 0.05, 0.075])
    # the last frame of each phase: 0.2, 0.125, 0.15, 0.175 s
    np.testing.assert_allclose(peaks, np.array([20.0, 12.5, 15.0, 17.5]) * a, rtol=1e-9)
    # the default time key is time_fall
    rec["time_fall"] = rec["time"] + 1.0
    phases, peaks = peak_force_over_phases(rec, scan_rate=10.0, n_phases=2, spec=spec)
    np.testing.assert_allclose(peaks, np.array([20.0, 15.0]) * a, rtol=1e-9)
    assert TEKSCAN_5250.n_side == 44
