"""The paper's plug-seedling pot as a packing of spheres (SI units inside; mm only in pot.json).

Geometry (Zeng et al. 2022, Table 1): an inverted square frustum, bottom side 20 mm at z = 0, top
side 40 mm at z = 45 mm, open at the top; the paper fills it with 2587 spheres of 1.3 mm radius.

Packing (``pack_pot``): gravity deposition into the frustum formed by five plane walls (bottom and
four inclined sides, extended upwards), then settling:

1. the spheres start on a jittered cubic lattice (spacing 2.2 R, a random shift per layer and a
   random jitter, all from the seed) inside the extended frustum, at rest;
2. they fall and settle under gravity, frictionless (mu = 0, rolling 0) and strongly damped
   (e = 0.1): frictionless deposition gives the densest random packing, and the paper's count
   (2587 spheres in 42 cm^3, solid fraction 0.567) needs nearly that with the walls' loosening;
3. the deposit uses a material 8x stiffer than the pot (G = 11.2 MPa) so that the contact
   overlaps left by the weight stay far below 1 % of the radius: the packing is a geometry, and
   the drop scenario forms its bonds stress-free on it;
4. a lid descends to the rim and presses the deposit level (frictionless), holds it, friction is
   switched on to lock the structure, and the lid is lifted; the deposit settles until its rms
   speed falls below 2 mm/s.  This press cycle runs at least ``min_cycles`` times and until the
   deposit rests below the rim;
5. a deposit still above the rim after ``max_cycles`` (it springs back: the pot is filled at the
   edge of what fits, solid fraction 0.567) gets one last press in which the lid stays at the rim
   while friction locks the structure: the packing then fits by construction (its top is the rim
   plus the lid's elastic overlap, far below 1 % of R at these loads), whatever the seed, the radius's
   last bit or the machine.  ``pot.json`` records ``press_cycles`` and ``lid_kept``.  Only a pot too
   full to be pressed to the rim without 1 % overlaps is refused.

The result is validated: every sphere inside the frustum (its distance to each side and the bottom
at least (1 - 1 %) R, its top below the rim), overlaps below 1 % of R.  Same seed, same packing.
"""
from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dem.atomic import atomic_path, write_text
from dem.errors import ScenarioError
from dem.runner import Probe

PAPER_N_PARTICLES = 2587
PAPER_RADIUS = 1.3e-3
PAPER_BONDS = 42027
TOP_SIDE = 0.040
BOTTOM_SIDE = 0.020
HEIGHT = 0.045
POT_MASS = 0.015            # kg, measured (Table 1); the workflow passes properties.json pot.mass_kg
MAX_OVERLAP = 0.01          # fraction of the radius


@dataclass
class Frustum:
    top_side: float = TOP_SIDE
    bottom_side: float = BOTTOM_SIDE
    height: float = HEIGHT

    @property
    def slope(self):
        """Outward lean of the sides: d(half width)/dz."""
        return 0.5 * (self.top_side - self.bottom_side) / self.height

    @property
    def volume(self):
        a1, a2 = self.bottom_side ** 2, self.top_side ** 2
        return self.height / 3.0 * (a1 + a2 + math.sqrt(a1 * a2))

    def half_width(self, z):
        return 0.5 * self.bottom_side + self.slope * np.asarray(z)

    def planes(self):
        """(points (5,3), inward unit normals (5,3)): bottom, +x, -x, +y, -y."""
        s = self.slope
        h = 0.5 * self.bottom_side
        k = 1.0 / math.sqrt(1.0 + s * s)
        points = np.array([[0, 0, 0], [h, 0, 0], [-h, 0, 0], [0, h, 0], [0, -h, 0]], float)
        normals = np.array([[0, 0, 1], [-k, 0, s * k], [k, 0, s * k], [0, -k, s * k], [0, k, s * k]], float)
        return points, normals

    def volume_below(self, z):
        """Volume of the frustum between z = 0 and z (z may exceed the height: extended sides)."""
        b = self.bottom_side
        s = 2.0 * self.slope
        return ((b + s * z) ** 3 - b ** 3) / (3.0 * s) if s > 0 else b * b * z


def wall_distances(x, frustum: Frustum):
    """(N,5) signed distances of the centres to the bottom and the four sides (positive inside)."""
    points, normals = frustum.planes()
    return np.einsum("nk,wk->nw", x, normals) - np.einsum("wk,wk->w", points, normals)[None, :]


def initial_lattice(n, radius, frustum: Frustum, rng, spacing_factor=2.2, jitter=0.05):
    """n non-overlapping centres on a jittered cubic lattice inside the (extended) frustum."""
    spacing = spacing_factor * radius
    margin = radius * (1.0 + 2.0 * jitter) + 1e-9
    pts = []
    z = radius * (1.0 + jitter) + 1e-6
    while len(pts) < n:
        hw = float(frustum.half_width(z)) - margin * math.sqrt(1.0 + frustum.slope ** 2)
        if hw > 0:
            m = int(math.floor(2.0 * hw / spacing)) + 1
            rest = 2.0 * hw - (m - 1) * spacing
            off = -hw + rng.uniform(0.0, 1.0, 2) * rest
            g = off[:, None] + spacing * np.arange(m)[None, :]
            gx, gy = np.meshgrid(g[0], g[1], indexing="ij")
            layer = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
            rng.shuffle(layer)
            pts.extend(layer.tolist())
        elif z > frustum.height:
            raise ScenarioError(f"pot: radius {radius * 1e3:.4g} mm too large for the frustum "
                                f"(bottom side {frustum.bottom_side * 1e3:.4g} mm)")
        z += spacing
        if z > 100 * frustum.height:
            raise ScenarioError("pot: cannot place the particles (check --radius and --n-particles)")
    x = np.array(pts[:n])
    x += rng.uniform(-jitter * radius, jitter * radius, x.shape)
    return x


def check_packing(x, radius, frustum: Frustum, tol=MAX_OVERLAP):
    """(ok, report dict): every sphere inside the frustum, overlaps < tol R."""
    from dem.neighbours import build_pair_list

    r = np.full(len(x), radius) if np.isscalar(radius) else np.asarray(radius)
    dist = wall_distances(x, frustum)
    wall_overlap = float(np.max((r[:, None] - dist) / r[:, None])) if len(x) else 0.0
    above = float(np.max((x[:, 2] + r) - frustum.height)) if len(x) else 0.0
    pi, pj, _ = build_pair_list(x, r, 1.0, 0.0)
    if len(pi):
        d = np.linalg.norm(x[pj] - x[pi], axis=1)
        pair_overlap = float(np.max((r[pi] + r[pj] - d) / np.minimum(r[pi], r[pj])))
    else:
        pair_overlap = 0.0
    rep = {"max_wall_overlap_rel": wall_overlap, "max_pair_overlap_rel": max(pair_overlap, 0.0),
           "max_height_above_rim_mm": above * 1e3}
    ok = wall_overlap < tol and pair_overlap < tol and above <= tol * float(np.min(r))
    return ok, rep


def _deposit_scenario(frustum, dt_fraction, lid_height, gravity=9.81):
    """The deposition's scenario settings (SI; the particles are given as arrays)."""
    points, normals = frustum.planes()
    names = ["bottom", "side_px", "side_mx", "side_py", "side_my"]
    walls = [{"name": nm, "point": p.tolist(), "normal": nv.tolist(), "material": "wall"}
             for nm, p, nv in zip(names, points, normals)]
    walls.append({"name": "lid", "point": [0.0, 0.0, lid_height], "normal": [0.0, 0.0, -1.0],
                  "material": "wall"})
    return {
        "time_step": {"rayleigh_fraction": dt_fraction},
        "duration": 0.3,                 # for the stability estimate; the loop below drives the run
        "gravity": [0.0, 0.0, -gravity],
        "output_interval": 1.0,
        "materials": {"pack": {"density": 630.0, "shear_modulus": 1.12e7, "poisson": 0.37},
                      "wall": {"density": 7850.0, "shear_modulus": 7.0e10, "poisson": 0.3}},
        "interactions": [
            {"materials": ["pack", "pack"], "restitution": 0.1, "static_friction": 0.0, "rolling_friction": 0.0},
            {"materials": ["pack", "wall"], "restitution": 0.1, "static_friction": 0.0, "rolling_friction": 0.0}],
        "walls": walls,
    }


def pack_pot(n_particles=PAPER_N_PARTICLES, radius=PAPER_RADIUS, seed=0, frustum=None,
             lid_speed=0.1, settle_rms_speed=2.0e-3, lock_friction=0.5, min_cycles=3, max_cycles=5, dt_fraction=0.3, threads=1, validate=True,
             verbose=False):
    """Gravity deposition of n spheres into the frustum, levelled and pressed by a lid descending
    to the rim (as a nursery tray is filled, scraped level and pressed), then settled with the lid
    removed.  Returns (positions (N,3), info dict).

    The steps: the count checked against the frustum (:func:`_solid_volume`), the spheres placed on a
    jittered lattice and the deposition's simulation built, the press protocol run as the time loop's
    probe (:class:`PressProtocol`, :func:`_press`), the deposit checked (:func:`_checked`) and described
    (:func:`_packing_info`)."""
    from dem.runner import build_simulation, set_threads
    from dem.scenario import Scenario

    frustum = frustum or Frustum()
    n_particles = int(n_particles)
    solid = _solid_volume(n_particles, radius, frustum)
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    x0 = initial_lattice(n_particles, radius, frustum, rng)
    lid0 = float(np.max(x0[:, 2])) + 1.5 * radius
    set_threads(threads)
    sc = Scenario.from_arrays(_deposit_scenario(frustum, dt_fraction, lid0), position=x0, radius=radius,
                              material="pack", source="pot packing")
    sim = build_simulation(sc)
    sim.compute_initial_forces()
    press = PressProtocol(sim, radius, frustum, lid0, lid_speed, settle_rms_speed, lock_friction, min_cycles,
                          max_cycles, verbose)
    _press(sim, sc, press, seed, n_particles, radius)
    x = sim.x.copy()
    rep = _checked(x, radius, frustum, n_particles, validate)
    return x, _packing_info(x, rep, sim, press, n_particles, radius, seed, frustum, solid, lid_speed, lock_friction,
                            settle_rms_speed, min_cycles, max_cycles, time.perf_counter() - t0)


def _solid_volume(n_particles, radius, frustum):
    """The spheres' volume (m^3), once the count and radius are checked to fit the frustum."""
    if n_particles < 1:
        raise ScenarioError(f"pot: --n-particles must be at least 1, got {n_particles}")
    if not (1e-5 <= radius <= 0.25 * frustum.bottom_side):
        raise ScenarioError(f"pot: radius {radius * 1e3:.4g} mm does not fit the frustum (bottom side "
                            f"{frustum.bottom_side * 1e3:.4g} mm; at most a quarter of it, at least 0.01 mm)")
    solid = n_particles * 4.0 / 3.0 * math.pi * radius ** 3
    if solid > 0.60 * frustum.volume:
        raise ScenarioError(
            f"pot: {n_particles} spheres of radius {radius * 1e3:.4g} mm do not fit the frustum: they "
            f"would need a solid fraction of {solid / frustum.volume:.3f} of its "
            f"{frustum.volume * 1e6:.4g} cm^3 (a poured and pressed random packing in a pot this "
            f"small reaches about 0.58)")
    return solid


class PressProtocol(Probe):
    """The packing protocol as the time loop's probe: it looks at the deposit every 5 ms (and when
    the lid reaches the rim) and moves it through press, hold, lock, release; it ends the run when
    the deposit rests below the rim (or after the confined press).  The lid (the scenario's last wall)
    starts at ``lid0`` descending at ``lid_speed``."""

    def __init__(self, sim, radius, frustum, lid0, lid_speed, settle_rms_speed, lock_friction, min_cycles,
                 max_cycles, verbose=False):
        self.radius, self.frustum, self.lid_speed = radius, frustum, lid_speed
        self.settle_rms_speed, self.lock_friction = settle_rms_speed, lock_friction
        self.min_cycles, self.max_cycles, self.verbose = min_cycles, max_cycles, verbose
        self.lid = sim.wall_point.shape[0] - 1
        self.chunk = max(1, int(round(0.005 / sim.dt)))
        self.lid_end = frustum.height
        sim.wall_velocity[self.lid, 2] = -lid_speed
        self.phase = "press"
        self.cycles = 1
        self.confined = self.cycles > max_cycles   # the last press: the lid stays at the rim
        self.settled = False
        self.t_press_end = self.t_lock = self.t_release = None
        self.max_time = (lid0 - frustum.height) / lid_speed + 0.3
        self.plan(sim)

    def plan(self, sim):
        """The next step to look at: the lid's arrival at the rim, or 5 ms on."""
        lid, lid_speed = self.lid, self.lid_speed
        self.lid_arrives = (self.phase == "press"
                            and sim.wall_point[lid, 2] - lid_speed * sim.dt * self.chunk <= self.lid_end)
        if self.lid_arrives:
            self.next_step = sim.step + max(0, int((sim.wall_point[lid, 2] - self.lid_end) / (lid_speed * sim.dt)))
        else:
            self.next_step = sim.step + self.chunk

    def press_again(self, sim):
        # frictionless, from just above the deposit's top, down to the rim
        sim.tables["static_friction"][:, :] = 0.0
        sim.wall_point[self.lid, 2] = float(np.max(sim.x[:, 2])) + 1.2 * self.radius
        sim.wall_velocity[self.lid, 2] = -self.lid_speed
        self.phase = "press"
        self.max_time = sim.time + (sim.wall_point[self.lid, 2] - self.frustum.height) / self.lid_speed + 0.3

    def observe(self, sim):
        lid, radius, frustum = self.lid, self.radius, self.frustum
        if self.lid_arrives:
            sim.wall_velocity[lid, 2] = 0.0
            sim.wall_point[lid, 2] = self.lid_end
            self.phase, self.t_press_end = "hold", sim.time
        rms = float(np.sqrt(np.mean(np.einsum("ij,ij->i", sim.v, sim.v))))
        if self.verbose:
            print(f"t={sim.time:.3f} {self.phase} rms={rms:.4f} lid={sim.wall_point[lid, 2] * 1e3:.2f}mm "
                  f"ztop={(np.max(sim.x[:, 2]) + radius) * 1e3:.2f}mm", flush=True)
        if self.phase == "hold" and sim.time > self.t_press_end + 0.01:
            # lock the pressed structure: friction on (the rattlers of a frictionless packing never rest)
            sim.tables["static_friction"][:, :] = self.lock_friction
            self.phase, self.t_lock = "lock", sim.time
        elif (self.phase == "lock" and sim.time > self.t_lock + 0.01
              and (rms < self.settle_rms_speed or sim.time > self.t_lock + 0.05)):
            if self.confined:
                self.settled = rms < self.settle_rms_speed
                return True  # the lid stays: the locked deposit rests below the rim
            sim.wall_point[lid, 2] = 1.0e3  # remove the lid
            self.phase, self.t_release = "release", sim.time
        elif self.phase == "release" and sim.time > self.t_release + 0.01 and rms < self.settle_rms_speed:
            if self.cycles >= self.min_cycles and check_packing(sim.x, radius, frustum)[0]:
                self.settled = True
                return True
            # press again (frictionless), like tapping: every pot gets at least min_cycles presses,
            # so that replicate seeds share one protocol; a deposit that springs back above the rim
            # gets more, and after max_cycles the confined press
            self.cycles += 1
            self.confined = self.cycles > self.max_cycles
            self.press_again(sim)
        if sim.time >= self.max_time:
            # a phase ran out of time (the deposit never came to rest): accept a fitting deposit,
            # else end with the confined press
            if self.confined or check_packing(sim.x, radius, frustum)[0]:
                return True
            self.cycles += 1
            self.confined = True
            self.press_again(sim)
        self.plan(sim)
        return False


def _press(sim, sc, press, seed, n_particles, radius):
    """Run the press protocol; a deposit that blows up while pressed is refused as too full."""
    from dem.errors import BlowUpError
    from dem.progress import RunProgress
    from dem.runner import run_loop
    progress = RunProgress(f"packing seed {seed}", total_steps=None)
    try:
        run_loop(sim, [press], sc, progress)
    except BlowUpError as exc:
        if press.phase in ("press", "hold", "lock"):
            raise ScenarioError(
                f"pot: {n_particles} spheres of radius {radius * 1e3:.4g} mm do not fit the frustum: "
                f"pressing them to the rim made the deposit unstable (t = {sim.time:.4g} s; use fewer "
                f"or smaller spheres): {exc}") from None
        raise RuntimeError(f"pot packing became unstable: {exc}") from None
    finally:
        progress.close(f"phase {press.phase}, {press.cycles} press(es)")


def _checked(x, radius, frustum, n_particles, validate):
    """The packing's check report (:func:`check_packing`); with ``validate``, a deposit that fails it is
    refused."""
    ok, rep = check_packing(x, radius, frustum)
    if not ok and validate:
        # the confined press holds every sphere below the rim, so only a pot too full to be pressed
        # to the rim without overlaps (or a deposit that never came to rest) gets here
        if rep["max_height_above_rim_mm"] > MAX_OVERLAP * radius * 1e3 or rep["max_pair_overlap_rel"] >= MAX_OVERLAP:
            raise ScenarioError(
                f"pot: {n_particles} spheres of radius {radius * 1e3:.4g} mm do not fit the frustum: "
                f"pressed to the rim, the deposit rises {rep['max_height_above_rim_mm']:.3g} mm above it "
                f"with overlaps of {100 * rep['max_pair_overlap_rel']:.3g} % of the radius (at most "
                f"{100 * MAX_OVERLAP:g} %; use fewer or smaller spheres)")
        raise RuntimeError(f"pot packing failed its checks: {rep}")
    return rep


def _packing_info(x, rep, sim, press, n_particles, radius, seed, frustum, solid, lid_speed, lock_friction,
                  settle_rms_speed, min_cycles, max_cycles, seconds):
    """pot.json's description of the packing: the fill, its solid fractions, the frustum, how it was
    packed, and the check report."""
    settled, cycles, confined = press.settled, press.cycles, press.confined
    fill = float(np.max(x[:, 2]) + radius)
    return {
        "n_particles": n_particles, "radius_mm": radius * 1e3, "seed": int(seed),
        "fill_height_mm": fill * 1e3,
        "packing_fraction": solid / frustum.volume_below(min(fill, frustum.height)),
        "packing_fraction_of_pot": solid / frustum.volume,
        "solid_volume_cm3": solid * 1e6,
        "frustum": {"top_side_mm": frustum.top_side * 1e3, "bottom_side_mm": frustum.bottom_side * 1e3,
                    "height_mm": frustum.height * 1e3, "volume_cm3": frustum.volume * 1e6},
        "settled": settled, "press_cycles": cycles, "lid_kept": confined, "settle_time_s": sim.time, "deposition_steps": int(sim.step),
        "deposition_time_step_s": sim.dt, "packing_seconds": seconds,
        "method": ("gravity deposition into plane walls (frictionless, e = 0.1, G = 11.2 MPa), pressed "
                   f"level by a lid descending at {lid_speed:g} m/s to the rim, friction {lock_friction:g} "
                   "switched on, lid removed, settled until rms speed < "
                   f"{settle_rms_speed * 1e3:g} mm/s; {cycles} press cycles (at least {min_cycles})"
                   + (f"; the last (after {max_cycles}) with the lid kept at the rim" if confined else "")),
        **rep,
    }


def particle_density(n_particles, radius, mass=POT_MASS, frustum=None, use_bulk_density=False):
    """Particle density: the pot's mass over the spheres' volume (default), or the bulk density
    mass / frustum volume (``use_bulk_density``: what EDEM users often do; it makes the model
    lighter than the pot by the solid fraction)."""
    frustum = frustum or Frustum()
    if not mass > 0:
        raise ScenarioError(f"pot: mass must be positive, got {mass!r} kg")
    if use_bulk_density:
        return mass / frustum.volume
    return mass / (n_particles * 4.0 / 3.0 * math.pi * radius ** 3)


def count_bonds(x, radius, bond_radius, formation_distance=None):
    """Number of bonds that form for a bond radius: pairs with centre distance < 2 R_B (default)."""
    from dem.neighbours import build_pair_list

    fd = 2.0 * bond_radius if formation_distance is None else formation_distance
    r = np.full(len(x), radius)
    pi, pj, _ = build_pair_list(np.ascontiguousarray(x, float), r, 0.0, fd)
    if len(pi) == 0:
        return 0
    d = np.linalg.norm(x[pj] - x[pi], axis=1)
    return int(np.count_nonzero(d < fd))


def bond_count_table(x, radius, bond_radii_mm=None, scale=1.0):
    """Rows (bond_radius_mm, formation_distance_mm, n_bonds, bonds_per_particle) for the paper's
    bond radii (default 1.56-2.60 mm); with scale != 1 (coarse pots) each bond radius is used
    multiplied by scale (particle radius / 1.3 mm) and reported as bond_radius_used_mm."""
    if bond_radii_mm is None:
        bond_radii_mm = np.round(np.linspace(1.56, 2.60, 9), 3)
    rows = []
    for rb in bond_radii_mm:
        used = float(rb) * scale
        nb = count_bonds(x, radius, used * 1e-3)
        row = {"bond_radius_mm": float(rb), "formation_distance_mm": 2.0 * used,
               "n_bonds": nb, "bonds_per_particle": nb / len(x)}
        if scale != 1.0:
            row["bond_radius_used_mm"] = used
        rows.append(row)
    return rows


# ----------------------------------------------------------------------------- files
def particles_csv_text(x, radius, material="pot"):
    lines = ["x,y,z,radius,material,vx,vy,vz,wx,wy,wz"]
    for p in x:
        lines.append(f"{p[0]:.12g},{p[1]:.12g},{p[2]:.12g},{radius:.12g},{material},0,0,0,0,0,0")
    return "\n".join(lines) + "\n"


def write_pot(outdir, x, info, radius):
    """DIR/particles.csv (scenario particle format, material 'pot') and DIR/pot.json, atomically."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    text = particles_csv_text(x, radius)
    write_text(outdir / "particles.csv", text)
    # the file it describes, so that a packing changed or truncated by hand is found (potcal.provenance)
    info = dict(info, particles_sha256=hashlib.sha256(text.encode()).hexdigest())
    write_text(outdir / "pot.json", json.dumps(info, indent=2) + "\n")


def read_pot(potdir):
    """(positions (N,3) m, radius m, info dict) of a pot written by :func:`write_pot`."""
    potdir = Path(potdir)
    try:
        info = json.loads((potdir / "pot.json").read_text())
        data = np.loadtxt(potdir / "particles.csv", delimiter=",", skiprows=1, usecols=(0, 1, 2, 3), ndmin=2)
    except (OSError, ValueError) as exc:
        raise ScenarioError(f"{potdir}: not a pot folder (particles.csv and pot.json): {exc}") from None
    return data[:, :3].copy(), float(data[0, 3]), info


def sphere_volume(radius):
    return 4.0 / 3.0 * math.pi * radius ** 3


# the paper's pot: 2587 spheres of 1.3 mm in the 40/20/45 mm frustum (42 cm^3), a solid fraction of 0.567
PAPER_SOLID_FRACTION = PAPER_N_PARTICLES * sphere_volume(PAPER_RADIUS) / Frustum().volume


def particle_count(radius, frustum=None, solid_fraction=PAPER_SOLID_FRACTION):
    """Spheres of ``radius`` (m) that fill ``frustum`` at ``solid_fraction`` (default the paper's 0.567):
    2587 of 1.3 mm in the paper's pot, more in a larger one."""
    frustum = frustum or Frustum()
    return max(1, int(round(solid_fraction * frustum.volume / sphere_volume(float(radius)))))


def default_radius(n_particles, solid_fraction=0.50, frustum=None):
    """1.3 mm for the paper's 2587 spheres in the paper's pot; for other counts (or another pot) the
    radius that fills the pot at a solid fraction of 0.50 (coarse spheres pack looser against the walls
    than the paper's 0.567)."""
    n = int(n_particles)
    frustum = frustum or Frustum()
    if n == PAPER_N_PARTICLES and frustum == Frustum():
        return PAPER_RADIUS
    return (solid_fraction * frustum.volume * 3.0 / (4.0 * math.pi * n)) ** (1.0 / 3.0)


def frustum_from_properties(pot: dict) -> Frustum:
    """The pot's frustum from properties.json's ``pot`` entry (its mean geometry from pots.csv, in m)."""
    try:
        return Frustum(top_side=float(pot["top_side_m"]), bottom_side=float(pot["bottom_side_m"]),
                       height=float(pot["height_m"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise ScenarioError(f"pot: properties.json's pot entry lacks its geometry "
                            f"(top_side_m, bottom_side_m, height_m): {exc}") from None


def write_bond_table(path, rows, plot=None, paper_bonds=PAPER_BONDS):
    """Bond counts as CSV (atomically); with plot=path.png also a figure."""
    path = Path(path)
    lines = ["bond_radius_mm,formation_distance_mm,n_bonds,bonds_per_particle"]
    lines += [f"{r['bond_radius_mm']:.4g},{r['formation_distance_mm']:.4g},{r['n_bonds']},"
              f"{r['bonds_per_particle']:.4g}" for r in rows]
    write_text(path, "\n".join(lines) + "\n")
    if plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5, 3.5))
        ax.plot([r["bond_radius_mm"] for r in rows], [r["n_bonds"] for r in rows], "o-", label="this pot")
        if paper_bonds:
            ax.axhline(paper_bonds, color="k", ls="--", label=f"paper ({paper_bonds})")
        ax.set_xlabel("bond radius R_B (mm); bonds form below 2 R_B")
        ax.set_ylabel("bonds")
        ax.legend()
        fig.tight_layout()
        with atomic_path(plot) as tmp:
            fig.savefig(tmp, dpi=120, format="png")
        plt.close(fig)


def build_pot(outdir, n_particles=PAPER_N_PARTICLES, radius=None, seed=0, mass=POT_MASS,
              use_bulk_density=False, bond_table=True, threads=1, frustum=None):
    """Pack, validate and write DIR/particles.csv, DIR/pot.json (and DIR/bond_counts.csv);
    returns the info dict.  Nothing is written if packing fails.  ``frustum``: the pot's shape (default
    the paper's 40/20/45 mm).  ``n_particles`` None: as many spheres of ``radius`` (default 1.3 mm) as
    fill the frustum at the paper's solid fraction (:func:`particle_count`); ``radius`` None: the
    radius that fills it with ``n_particles`` (:func:`default_radius`)."""
    frustum = frustum or Frustum()
    if n_particles is None:
        radius = PAPER_RADIUS if radius is None else float(radius)
        n_particles = particle_count(radius, frustum)
    if int(n_particles) < 1:
        raise ScenarioError(f"pot: --n-particles must be at least 1, got {n_particles}")
    n_particles = int(n_particles)
    radius = default_radius(n_particles, frustum=frustum) if radius is None else float(radius)
    density = particle_density(n_particles, radius, mass, frustum, use_bulk_density)
    x, info = pack_pot(n_particles, radius, seed, frustum=frustum, threads=threads)
    info["mass_kg"] = float(mass)
    info["density_basis"] = "bulk density (mass / pot volume)" if use_bulk_density else "pot mass / sphere volume"
    info["particle_density_kg_m3"] = density
    info["model_mass_kg"] = density * info["solid_volume_cm3"] * 1e-6
    if bond_table:
        rows = bond_count_table(x, radius, scale=radius / PAPER_RADIUS)
        info["bond_counts"] = rows
        info["paper_bonds"] = PAPER_BONDS
    write_pot(outdir, x, info, radius)
    if bond_table:
        write_bond_table(Path(outdir) / "bond_counts.csv", rows)
    return info
