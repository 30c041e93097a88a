"""ParaView output: binary VTK (.vtu) frames of particles, bonds and walls, and a .pvd series that gives
each frame its physical time.

A frame holds two unstructured grids: ``particles_NNNNN.vtu`` (a vertex cell per particle and a line cell
per intact bond; point data id, radius, material, velocity, angular velocity, force; cell data the cell
kind and each bond's normal force (positive in compression), shear force, twisting and bending moment)
and ``walls_NNNNN.vtu`` (each plane wall as a square patch, cell data its index).  ``series.pvd`` lists them as parts 0 and 1
at their times (seconds).  In ParaView: open series.pvd, then Glyph (sphere, scale by ``radius``, factor
2) for the particles; the bonds show as lines.  Written with pyevtk (raw appended binary); the folder is
written next to its final place and moved in, so a failed write leaves nothing behind.
"""
from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .bonds import unpack_bond_state

VTK_VERTEX, VTK_LINE, VTK_QUAD = 1, 3, 9
CELL_PARTICLE, CELL_BOND = 0, 1


@dataclass
class Frame:
    """The state one VTK frame shows (copies, so the run may go on)."""
    time: float
    position: np.ndarray            # (n, 3) m
    radius: np.ndarray              # (n,) m
    material: np.ndarray            # (n,) index
    velocity: np.ndarray            # (n, 3) m/s
    angular_velocity: np.ndarray    # (n, 3) rad/s
    force: np.ndarray               # (n, 3) N, at the last force evaluation
    bond_i: np.ndarray              # (b,) the intact bonds' ends
    bond_j: np.ndarray
    bond_normal_force: np.ndarray   # (b,) N, positive in compression (dem.bonds)
    bond_shear_force: np.ndarray    # (b,) N, magnitude
    bond_twisting_moment: np.ndarray  # (b,) N m, magnitude
    bond_bending_moment: np.ndarray   # (b,) N m, magnitude
    wall_point: np.ndarray          # (w, 3) m
    wall_normal: np.ndarray         # (w, 3)


def frame_of(sim) -> Frame:
    """A frame of a :class:`dem.engine.Simulation` at its current step."""
    nb = int(sim.bond_i.shape[0])
    intact = np.nonzero(sim.intact[:nb])[0] if nb else np.zeros(0, np.int64)
    fn, fs, mt, mb = unpack_bond_state(sim.bond_state, nb)
    return Frame(time=float(sim.time), position=sim.x.copy(), radius=sim.radius.copy(),
                 material=sim.material.copy(), velocity=sim.v.copy(), angular_velocity=sim.w.copy(),
                 force=sim.force.copy(), bond_i=sim.bond_i[intact].copy(), bond_j=sim.bond_j[intact].copy(),
                 bond_normal_force=fn[intact], bond_shear_force=np.linalg.norm(fs[intact], axis=1),
                 bond_twisting_moment=np.abs(mt[intact]), bond_bending_moment=np.linalg.norm(mb[intact], axis=1),
                 wall_point=sim.wall_point.copy(), wall_normal=sim.wall_normal.copy())


def _columns(a):
    a = np.asarray(a, dtype=np.float64)
    return tuple(np.ascontiguousarray(a[:, k]) for k in range(3))


def _write_particles(path_base, fr: Frame):
    from pyevtk.hl import unstructuredGridToVTK

    n, b = len(fr.radius), len(fr.bond_i)
    x, y, z = _columns(fr.position)
    conn = np.concatenate([np.arange(n, dtype=np.int64),
                           np.column_stack([fr.bond_i, fr.bond_j]).astype(np.int64).ravel()])
    offsets = np.concatenate([np.arange(1, n + 1, dtype=np.int64), n + 2 * np.arange(1, b + 1, dtype=np.int64)])
    types = np.concatenate([np.full(n, VTK_VERTEX, np.uint8), np.full(b, VTK_LINE, np.uint8)])

    def per_bond(values):
        return np.ascontiguousarray(np.concatenate([np.zeros(n), np.asarray(values, np.float64)]))

    cell_data = {
        "cell_kind": np.ascontiguousarray(np.concatenate([np.full(n, CELL_PARTICLE), np.full(b, CELL_BOND)]).astype(np.int32)),
        "bond_normal_force": per_bond(fr.bond_normal_force),
        "bond_shear_force": per_bond(fr.bond_shear_force),
        "bond_twisting_moment": per_bond(fr.bond_twisting_moment),
        "bond_bending_moment": per_bond(fr.bond_bending_moment),
    }
    point_data = {
        "id": np.arange(n, dtype=np.int64),
        "radius": np.ascontiguousarray(fr.radius, dtype=np.float64),
        "material": np.ascontiguousarray(fr.material, dtype=np.int32),
        "velocity": _columns(fr.velocity),
        "angular_velocity": _columns(fr.angular_velocity),
        "force": _columns(fr.force),
    }
    unstructuredGridToVTK(str(path_base), x, y, z, connectivity=conn, offsets=offsets, cell_types=types,
                          cellData=cell_data, pointData=point_data)


def wall_patches(fr: Frame, size=None):
    """Corners (4 per wall) of a square patch of each plane wall, centred where the particles' centroid
    projects onto it; ``size`` (m) defaults to twice the particles' extent."""
    centre = fr.position.mean(axis=0) if len(fr.position) else np.zeros(3)
    if size is None:
        extent = np.ptp(fr.position, axis=0).max() + 2 * float(np.max(fr.radius)) if len(fr.position) else 1.0
        size = 2.0 * extent
    corners = []
    for p, nrm in zip(fr.wall_point, fr.wall_normal):
        nrm = nrm / np.linalg.norm(nrm)
        a = np.cross(nrm, [1.0, 0.0, 0.0] if abs(nrm[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        c = np.cross(nrm, a)
        foot = centre - np.dot(centre - p, nrm) * nrm
        h = 0.5 * size
        corners += [foot - h * a - h * c, foot + h * a - h * c, foot + h * a + h * c, foot - h * a + h * c]
    return np.array(corners).reshape(-1, 3)


def _write_walls(path_base, fr: Frame, size=None):
    from pyevtk.hl import unstructuredGridToVTK

    w = len(fr.wall_point)
    pts = wall_patches(fr, size)
    x, y, z = _columns(pts) if w else (np.zeros(0), np.zeros(0), np.zeros(0))
    unstructuredGridToVTK(str(path_base), x, y, z, connectivity=np.arange(4 * w, dtype=np.int64),
                          offsets=4 * np.arange(1, w + 1, dtype=np.int64),
                          cell_types=np.full(w, VTK_QUAD, np.uint8),
                          cellData={"wall": np.arange(w, dtype=np.int32)})


def write_series(folder, frames, wall_size=None) -> Path:
    """Write ``frames`` (a list of :class:`Frame`) as FOLDER/particles_NNNNN.vtu, walls_NNNNN.vtu and
    FOLDER/series.pvd, replacing FOLDER as a whole (written next to it, then moved in)."""
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = folder.parent / f".tmp-{folder.name}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        rows = []
        for k, fr in enumerate(frames):
            _write_particles(tmp / f"particles_{k:05d}", fr)
            _write_walls(tmp / f"walls_{k:05d}", fr, wall_size)
            rows += [f'    <DataSet timestep="{fr.time!r}" part="0" file={quoteattr(f"particles_{k:05d}.vtu")}/>',
                     f'    <DataSet timestep="{fr.time!r}" part="1" file={quoteattr(f"walls_{k:05d}.vtu")}/>']
        (tmp / "series.pvd").write_text(
            '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            "  <Collection>\n" + "\n".join(rows) + "\n  </Collection>\n</VTKFile>\n")
        if folder.exists():
            shutil.rmtree(folder)
        os.replace(tmp, folder)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return folder / "series.pvd"
