"""The vectorised bond block against the bond-by-bond kernel (to the last bit) and against an
independent numpy transcription of the parallel-bond update (to round-off)."""
import numpy as np
import pytest

from dem.bonds import (bond_forces, bond_forces_reference, bond_permanent_set_force, bond_section,
                       pack_bond_state, unpack_bond_state)

R = 1.0e-3
SN = 1.0e10
ST = 0.6e10
BOND_RADIUS = 0.8e-3
DT = 1.0e-6


def random_bonds(seed, n_bonds=64 * 5 + 37, n_particles=400):
    """A random bonded state with every special case of the block: broken bonds, bonds about to
    break, large turns (|twist| >= 1e-3) and stored vectors far off the tangent plane (e >= 1e-4),
    and a short last block.  Few particles: long runs of bonds with the same i (a pot has about
    16), with special cases inside them."""
    rng = np.random.default_rng(seed)
    n = n_particles
    x = rng.uniform(0.0, 0.02, (n, 3))
    i = rng.integers(0, n - 1, n_bonds)
    j = i + 1 + rng.integers(0, n - 1 - i)
    order = np.lexsort((j, i))
    i, j = i[order], j[order]
    # put each j at about 2.1 R from its i, in a random direction
    u = rng.normal(size=(n_bonds, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    x[j] = x[i] + 2.1 * R * u           # a particle can be moved more than once: fine, any geometry
    radius = rng.uniform(0.8 * R, 1.2 * R, n)
    v = rng.normal(0.0, 0.5, (n, 3))
    w = rng.normal(0.0, 50.0, (n, 3))
    area, polar = bond_section(BOND_RADIUS)
    fn = rng.normal(0.0, 1.0, n_bonds)
    ft = rng.normal(0.0, 0.3, (n_bonds, 3))
    mn = rng.normal(0.0, 1e-4, n_bonds)
    mt = rng.normal(0.0, 1e-4, (n_bonds, 3))
    d = x[j] - x[i]
    nrm = d / np.linalg.norm(d, axis=1)[:, None]
    # most stored vectors in their tangent plane (as they are after a step), up to 1e-3 off
    for vec, scale in ((ft, 1e-3), (mt, 1e-3)):
        vec -= np.sum(vec * nrm, axis=1)[:, None] * nrm
        vec += rng.uniform(-scale, scale, (n_bonds, 1)) * np.linalg.norm(vec, axis=1)[:, None] * nrm
    off = rng.choice(n_bonds, 12, replace=False)     # far off the plane: e >= 1e-4
    ft[off] += 0.3 * np.linalg.norm(ft[off], axis=1)[:, None] * nrm[off]
    spin = rng.choice(n_bonds, 12, replace=False)    # turning fast about the bond axis
    w[i[spin]] = 3000.0 * nrm[spin]
    w[j[spin]] = 3000.0 * nrm[spin]
    intact = np.ones(n_bonds, np.uint8)
    intact[rng.choice(n_bonds, 20, replace=False)] = 0
    for a in (fn, mn):
        a[intact == 0] = 0.0
    for a in (ft, mt):
        a[intact == 0] = 0.0
    # strengths such that some bonds break this step
    sigma = -fn / area + 2.0 * np.linalg.norm(mt, axis=1) * BOND_RADIUS / polar
    strength = float(np.quantile(sigma[intact == 1], 0.97))
    return dict(x=x, v=v, w=w, radius=radius, bond_i=i, bond_j=j, intact=intact, fn=fn, ft=ft,
                mn=mn, mt=mt, strength=strength, off=off, spin=spin)


def run(kernel, st, step=7):
    nb = st["bond_i"].shape[0]
    out = dict(intact=st["intact"].copy(), broken_at=np.full(nb, -1, np.int64),
               f=np.full((nb, 3), np.nan), ti=np.full((nb, 3), np.nan), tj=np.full((nb, 3), np.nan))
    state = pack_bond_state(st["fn"], st["ft"], st["mn"], st["mt"], st.get("permanent"))
    kernel(st["x"], st["v"], st["w"], st["radius"], st["bond_i"], st["bond_j"], out["intact"],
           state, SN, ST, BOND_RADIUS, st["strength"], 1e12, st.get("compressive_strength", np.inf),
           st.get("unloading_stiffness_ratio", 1.0), DT, step, out["broken_at"], out["f"],
           out["ti"], out["tj"])
    out["fn"], out["ft"], out["mn"], out["mt"] = unpack_bond_state(state, nb)
    out["permanent"] = bond_permanent_set_force(state, nb)
    out["state"] = state
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_block_equals_bond_by_bond_kernel_bitwise(seed):
    st = random_bonds(seed)
    a = run(bond_forces, st)
    b = run(bond_forces_reference, st)
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    # every special case was exercised
    newly_broken = (st["intact"] == 1) & (a["intact"] == 0)
    assert newly_broken.sum() >= 3 and np.all(a["broken_at"][newly_broken] == 7)
    assert np.all(a["f"][st["intact"] == 0] == 0.0)
    assert np.all(np.isfinite(a["f"]))


@pytest.mark.parametrize("seed", [0, 1])
def test_block_equals_bond_by_bond_kernel_bitwise_with_hysteresis_and_yield(seed):
    """The hysteretic normal force (u = 6) with a plateau, from random permanent sets: bonds on the
    loading line, below it and at the plateau, in the vectorised block as bond by bond, to the bit."""
    st = random_bonds(seed)
    rng = np.random.default_rng(seed + 100)
    u = 6.0
    # permanent sets around those of the stored forces' loading line, P = (u - 1) F: half above, half below
    st["permanent"] = np.maximum(st["fn"], 0.0) * (u - 1.0) * rng.uniform(0.5, 1.5, st["fn"].size)
    st["unloading_stiffness_ratio"] = u
    area, _ = bond_section(BOND_RADIUS)
    st["compressive_strength"] = float(np.quantile(st["fn"], 0.9)) / area
    a = run(bond_forces, st)
    b = run(bond_forces_reference, st)
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    on = a["intact"] == 1
    grew = on & (a["permanent"] > st["permanent"])
    capped = on & np.isclose(a["fn"], st["compressive_strength"] * area, rtol=1e-12, atol=0.0)
    assert grew.sum() >= 20 and capped.sum() >= 5 and (on & ~grew).sum() >= 20


def test_bond_state_packs_and_unpacks():
    st = random_bonds(5, n_bonds=130)
    p = np.arange(130.0)
    state = pack_bond_state(st["fn"], st["ft"], st["mn"], st["mt"], p)
    back = unpack_bond_state(state, 130)
    for a, b in zip(back, (st["fn"], st["ft"], st["mn"], st["mt"])):
        assert np.array_equal(a, b)
    assert np.array_equal(bond_permanent_set_force(state, 130), p)


def numpy_bond_update(st):
    """The parallel-bond update written out in numpy (exact cos/sin and square roots)."""
    x, v, w, r, i, j = st["x"], st["v"], st["w"], st["radius"], st["bond_i"], st["bond_j"]
    area, polar = bond_section(BOND_RADIUS)
    d_vec = x[j] - x[i]
    d = np.linalg.norm(d_vec, axis=1)
    n = d_vec / d[:, None]
    li = 0.5 * (d + r[i] - r[j])
    lj = d - li
    twist = 0.5 * np.sum((w[i] + w[j]) * n, axis=1) * DT

    def transport(u):
        t = u - np.sum(u * n, axis=1)[:, None] * n
        length = np.linalg.norm(t, axis=1)
        t *= np.divide(np.linalg.norm(u, axis=1), length, out=np.ones_like(length), where=length > 0)[:, None]
        return t * np.cos(twist)[:, None] + np.cross(n, t) * np.sin(twist)[:, None]

    fs = transport(st["ft"])
    mb = transport(st["mt"])
    vr = v[j] - v[i] - (lj[:, None] * np.cross(w[j], n) + li[:, None] * np.cross(w[i], n))
    vn = np.sum(vr * n, axis=1)
    wr = w[j] - w[i]
    wn = np.sum(wr * n, axis=1)
    fn = st["fn"] - SN * area * DT * vn
    fs -= ST * area * DT * (vr - vn[:, None] * n)
    mn = st["mn"] - ST * polar * DT * wn
    mb -= SN * 0.5 * polar * DT * (wr - wn[:, None] * n)
    lever = np.cross(n, fs)
    m = mn[:, None] * n + mb
    return dict(fn=fn, ft=fs, mn=mn, mt=mb, f=fn[:, None] * n + fs, ti=-m - li[:, None] * lever,
                tj=m - lj[:, None] * lever)


def test_block_matches_numpy_transcription():
    st = random_bonds(3)
    st["strength"] = 1e300   # nothing breaks
    st["intact"][:] = 1
    got = run(bond_forces, st)
    want = numpy_bond_update(st)
    for k, ref in want.items():
        scale = np.max(np.abs(ref))
        assert np.max(np.abs(got[k] - ref)) <= 1e-12 * scale, k
    # the special bonds too (they take the exact path)
    for sel in (st["off"], st["spin"]):
        assert np.allclose(got["ft"][sel], want["ft"][sel], rtol=1e-12, atol=1e-14 * np.max(np.abs(want["ft"])))


def test_transport_keeps_the_length_of_the_stored_shear_force():
    """With no relative motion the stored shear force only turns: its length is kept (series
    or exact), for small and for large departures from the tangent plane."""
    st = random_bonds(4)
    st["strength"] = 1e300
    st["intact"][:] = 1
    st["v"][:] = 0.0
    st["w"][:] = 0.0
    got = run(bond_forces, st)
    before = np.linalg.norm(st["ft"], axis=1)
    after = np.linalg.norm(got["ft"], axis=1)
    loaded = before > 0.0               # the bonds created broken carry nothing
    assert loaded.sum() > 300 and np.all(after[~loaded] == 0.0)
    assert np.max(np.abs(after - before)[loaded] / before[loaded]) < 1e-14
    d = st["x"][st["bond_j"]] - st["x"][st["bond_i"]]
    n = d / np.linalg.norm(d, axis=1)[:, None]
    assert np.max(np.abs(np.sum(got["ft"] * n, axis=1))[loaded] / after[loaded]) < 1e-14
