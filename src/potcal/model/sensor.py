"""Virtual pressure sensor: what a Tekscan 5250 mat under the plate would have read.

The paper measured the impact with a Tekscan I-Scan 5250 sensor (245.9 x 245.9 mm sensing area,
3.2 sensels per cm^2, i.e. 44 x 44 sensels of 5.59 mm pitch, 0-0.179 MPa, scanned at up to 100 Hz)
and took the force as F = P A: the average contact stress over the loaded sensels times the loaded
area, which is the sum over sensels of their (clipped) pressure times the sensel area.

This module applies that measurement model to stored plate contacts (``plate_contacts.npz`` of a
drop, or ``wall_contacts.npz`` of a scenario run), so no rerun is needed:

* each contact's compressive normal force goes to the sensel under its contact point (Hertz
  contact radii, 0.1-0.5 mm, are far below the 5.6 mm pitch), pressure = load / sensel area;
* a frame is taken at the scan times t_k = phase + k / scan_rate; between stored samples the
  sensel pressures are interpolated linearly in time; there is no reading outside the stored span;
* each sensel reading is clipped at the saturation pressure, readings below the noise threshold
  are zero, and (optionally) quantised to ``levels`` steps of the range (8-bit electronics: 255);
* the frame's force is sum(P A_sensel); contact area = loaded sensels x A_sensel; mean pressure
  = force / area.  The sensor's impact force is the largest frame force.

SI units throughout (Pa, m, s, N).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dem.errors import ScenarioError


@dataclass
class SensorSpec:
    """A pressure mat centred at (centre_x, centre_y) on the plate."""
    side: float = 0.2459                 # m, square sensing area
    sensels_per_cm2: float = 3.2
    saturation: float = 0.179e6          # Pa
    noise_threshold: float = 0.0         # Pa; a sensel reading below this is 0
    levels: int | None = None            # quantisation steps over [0, saturation]; None: none
    centre_x: float = 0.0
    centre_y: float = 0.0

    @property
    def n_side(self):
        return int(round(self.side * math.sqrt(self.sensels_per_cm2 * 1.0e4)))

    @property
    def pitch(self):
        return self.side / self.n_side

    @property
    def sensel_area(self):
        return self.pitch ** 2

    def validate(self):
        for name in ("side", "sensels_per_cm2", "saturation"):
            if not getattr(self, name) > 0:
                raise ScenarioError(f"sensor: {name} must be positive, got {getattr(self, name)!r}")
        if self.noise_threshold < 0:
            raise ScenarioError(f"sensor: noise_threshold must be >= 0, got {self.noise_threshold!r}")
        if self.levels is not None and int(self.levels) < 1:
            raise ScenarioError(f"sensor: levels must be >= 1, got {self.levels!r}")


TEKSCAN_5250 = SensorSpec()


@dataclass
class SensorReading:
    times: np.ndarray            # frame times (s)
    force: np.ndarray            # N, per frame
    contact_area: np.ndarray     # m^2, per frame
    mean_pressure: np.ndarray    # Pa, per frame (0 where nothing is loaded)
    peak_pressure: np.ndarray    # Pa, per frame
    n_saturated: np.ndarray      # sensels at saturation, per frame
    spec: SensorSpec = None
    scan_rate: float = 0.0
    phase: float = 0.0
    frames: np.ndarray | None = None   # (n_frames, n, n) Pa, with keep_frames=True
    extra: dict = field(default_factory=dict)

    @property
    def peak_force(self):
        return float(self.force.max()) if self.force.size else 0.0

    def summary(self):
        k = int(np.argmax(self.force)) if self.force.size else -1
        return {"sensor_peak_force_N": self.peak_force,
                "sensor_peak_time_s": float(self.times[k]) if k >= 0 else None,
                "sensor_contact_area_mm2_at_peak": float(self.contact_area[k] * 1e6) if k >= 0 else None,
                "sensor_mean_pressure_kPa_at_peak": float(self.mean_pressure[k] * 1e-3) if k >= 0 else None,
                "sensor_saturated_sensels_max": int(self.n_saturated.max()) if self.force.size else 0,
                "scan_rate_Hz": self.scan_rate, "phase_s": self.phase, "n_frames": int(self.force.size)}


def load_contacts(source):
    """Plate contacts as a dict of arrays from a run folder, an npz path or a dict."""
    if isinstance(source, dict):
        return source
    p = Path(source)
    if p.is_dir():
        for name in ("plate_contacts.npz", "wall_contacts.npz"):
            if (p / name).exists():
                p = p / name
                break
        else:
            raise ScenarioError(f"{source}: no plate_contacts.npz or wall_contacts.npz in this folder")
    try:
        with np.load(p) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError) as exc:
        raise ScenarioError(f"{p}: cannot read contact records: {exc}") from None


def sensel_loads(x, y, normal_force, spec: SensorSpec):
    """(n, n) compressive load (N) per sensel; contacts outside the mat are ignored."""
    n = spec.n_side
    grid = np.zeros((n, n))
    if len(normal_force) == 0:
        return grid
    ix = np.floor((np.asarray(x) - spec.centre_x + 0.5 * spec.side) / spec.pitch).astype(np.int64)
    iy = np.floor((np.asarray(y) - spec.centre_y + 0.5 * spec.side) / spec.pitch).astype(np.int64)
    f = np.maximum(np.asarray(normal_force, float), 0.0)
    ok = (ix >= 0) & (ix < n) & (iy >= 0) & (iy < n)
    np.add.at(grid, (ix[ok], iy[ok]), f[ok])
    return grid


def sensor_response(pressure, spec: SensorSpec):
    """Sensel readings (Pa) from true sensel pressures: clip, threshold, quantise."""
    p = np.minimum(np.maximum(pressure, 0.0), spec.saturation)
    if spec.levels:
        step = spec.saturation / int(spec.levels)
        p = np.floor(p / step + 1e-9) * step
    p = np.where(p < spec.noise_threshold, 0.0, p)
    return p


def read_sensor(contacts, scan_rate=100.0, phase=0.0, spec: SensorSpec = TEKSCAN_5250,
                time_key="time_fall", keep_frames=False, wall=None) -> SensorReading:
    """Frames of the sensor at times phase + k / scan_rate within the stored span.

    contacts: dict / npz path / run folder (plate_contacts.npz or wall_contacts.npz format);
    time_key: 'time_fall' (from the release, drop runs) or 'time' (run time); falls back to 'time'.
    wall: index of the wall to read for multi-wall records (default: all, i.e. the plate only for drops).
    """
    spec.validate()
    if not scan_rate > 0:
        raise ScenarioError(f"sensor: scan_rate must be positive, got {scan_rate!r}")
    c = load_contacts(contacts)
    times = np.asarray(c[time_key] if time_key in c else c["time"], float)
    offsets = np.asarray(c["offsets"], np.int64)
    xs, ys, fn = np.asarray(c["x"]), np.asarray(c["y"]), np.asarray(c["normal_force"])
    wsel = None if wall is None else (np.asarray(c["wall"]) == wall)
    interval = 1.0 / scan_rate
    if times.size == 0:
        empty = np.zeros(0)
        return SensorReading(empty, empty, empty, empty, empty, np.zeros(0, int), spec, scan_rate, phase)
    k0 = math.ceil((times[0] - phase) / interval - 1e-9)
    k1 = math.floor((times[-1] - phase) / interval + 1e-9)
    frame_t = phase + interval * np.arange(k0, k1 + 1)
    area = spec.sensel_area

    def loads(s):
        a, b = offsets[s], offsets[s + 1]
        if wsel is not None:
            m = wsel[a:b]
            return sensel_loads(xs[a:b][m], ys[a:b][m], fn[a:b][m], spec)
        return sensel_loads(xs[a:b], ys[a:b], fn[a:b], spec)

    out = {k: [] for k in ("force", "area", "mean", "peak", "sat")}
    frames = []
    for t in frame_t:
        s = int(np.searchsorted(times, t, side="right") - 1)
        s = min(max(s, 0), times.size - 1)
        if s < times.size - 1 and times[s + 1] > times[s]:
            lam = (t - times[s]) / (times[s + 1] - times[s])
            load = (1.0 - lam) * loads(s) + lam * loads(s + 1) if lam > 0 else loads(s)
        else:
            load = loads(s)
        p = sensor_response(load / area, spec)
        loaded = p > 0
        force = float(np.sum(p) * area)
        a_c = float(np.count_nonzero(loaded) * area)
        out["force"].append(force)
        out["area"].append(a_c)
        out["mean"].append(force / a_c if a_c > 0 else 0.0)
        out["peak"].append(float(p.max()))
        out["sat"].append(int(np.count_nonzero(p >= spec.saturation * (1 - 1e-12))))
        if keep_frames:
            frames.append(p)
    return SensorReading(frame_t, np.array(out["force"]), np.array(out["area"]), np.array(out["mean"]),
                         np.array(out["peak"]), np.array(out["sat"], int), spec, scan_rate, phase,
                         np.array(frames) if keep_frames else None)


def peak_force_over_phases(contacts, scan_rate=100.0, n_phases=20, spec: SensorSpec = TEKSCAN_5250,
                           time_key="time_fall"):
    """Sensor peak force for n_phases evenly spaced phases of the scan: (phases, peak forces)."""
    phases = np.arange(n_phases) / (n_phases * scan_rate)
    c = load_contacts(contacts)
    peaks = np.array([read_sensor(c, scan_rate, ph, spec, time_key).peak_force for ph in phases])
    return phases, peaks
