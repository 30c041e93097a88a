"""Edits of the bonds' block kernel timed against today's, on the default study's pot (issue 13: the cost).

    .venv/bin/python benchmarks/dem/bench_bond_variants.py --pot DIR --params FILE [--rounds 21] [--calls 100] [--json FILE]

DIR, FILE as for bench_kernels_pot.py (a packing of the default study and a run's ``parameters_paper_units``).
Each variant is today's ``dem.bonds.bond_block`` and ``bond_chunk`` source with one edit (text replaced; the
script stops when the text is not found, i.e. when the kernel has changed), compiled here, and run as the
drop runs it: one chunk, every bond added to the particles' sums, one thread, on the pot 3000 steps into the
350 mm drop.  A variant must give today's bond state, breakages and sums to the last bit (checked; one that
differs is reported and not timed).  Each round times today's kernel and the variant, --calls calls each, from
fresh copies of the same state, in alternating order; the figure is the median over the rounds of the
per-round ratio variant / today (below 1: faster).  ``control`` is an unedited copy: its ratio shows what
this machine's noise does to the others.  Prints one JSON line per variant.

The edits (none changes a number):
  gather_unrolled     the gather of each bond's particle data written out, without the loop over x, y, z;
  state_in_place      the arithmetic reads the bond's state from the state array instead of a copy in the
                      block's scratch rows, and a bond to be redone (or done beforehand) keeps its old state
                      by a select, so nothing has to be copied back for it;
  i_sums_in_registers the sums of particle i, shared by consecutive bonds (sorted by i), kept in registers
                      while i does not change, instead of read and written back bond by bond.
"""
import argparse
import inspect
import json
import sys
import textwrap
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_kernels_pot import default_pot_into_the_drop  # noqa: E402

from dem import bonds, contacts  # noqa: E402

GATHER = ("""        for c in range(3):
            s[c, k] = x[j, c] - x[i, c]
            s[5 + c, k] = v[j, c] - v[i, c]
            s[8 + c, k] = w[i, c]
            s[11 + c, k] = w[j, c]
        s[3, k] = radius[i]
        s[4, k] = radius[j]
""", """        s[0, k] = x[j, 0] - x[i, 0]
        s[1, k] = x[j, 1] - x[i, 1]
        s[2, k] = x[j, 2] - x[i, 2]
        s[3, k] = radius[i]
        s[4, k] = radius[j]
        s[5, k] = v[j, 0] - v[i, 0]
        s[6, k] = v[j, 1] - v[i, 1]
        s[7, k] = v[j, 2] - v[i, 2]
        s[8, k] = w[i, 0]
        s[9, k] = w[i, 1]
        s[10, k] = w[i, 2]
        s[11, k] = w[j, 0]
        s[12, k] = w[j, 1]
        s[13, k] = w[j, 2]
""")

STATE_IN_PLACE = [
    ("    s = np.empty((32, 64))\n", "    s = np.empty((33, 64))\n"),
    ("        s[4, k] = radius[j]\n",
     "        s[4, k] = radius[j]\n        s[32, k] = 1.0 if (j >= p_hi or intact[b] == 0) else 0.0\n"),
    ("            s[f, k] = 0.0\n        s[0, k] = 1.0\n",
     "            s[f, k] = 0.0\n        s[0, k] = 1.0\n        s[32, k] = 0.0\n"),
    ("""    for f in range(9):       # the block's state, row by row (its unused tail is 0)
        for k in range(64):
            s[14 + f, k] = state[block, f, k]
""", ""),
    ("""    for k in range(64):      # B
""", """    for k in range(64):      # B
        o0 = state[block, 0, k]
        o1 = state[block, 1, k]
        o2 = state[block, 2, k]
        o3 = state[block, 3, k]
        o4 = state[block, 4, k]
        o5 = state[block, 5, k]
        o6 = state[block, 6, k]
        o7 = state[block, 7, k]
        o8 = state[block, 8, k]
"""),
    ("""                                  s[14, k], s[15, k], s[16, k], s[17, k], s[18, k], s[19, k],
                                  s[20, k], s[21, k], s[22, k], kn,""",
     """                                  o0, o1, o2, o3, o4, o5, o6, o7, o8, kn,"""),
    ("""        s[0, k] = 1.0 if exact else 0.0
        s[1, k] = fn
        s[2, k] = fsx
        s[3, k] = fsy
        s[4, k] = fsz
        s[5, k] = mn
        s[6, k] = mbx
        s[7, k] = mby
        s[8, k] = mbz
        s[9, k] = plastic
""", """        keep = exact or s[32, k] != 0.0
        s[0, k] = 1.0 if exact else 0.0
        s[1, k] = o0 if keep else fn
        s[2, k] = o1 if keep else fsx
        s[3, k] = o2 if keep else fsy
        s[4, k] = o3 if keep else fsz
        s[5, k] = o4 if keep else mn
        s[6, k] = o5 if keep else mbx
        s[7, k] = o6 if keep else mby
        s[8, k] = o7 if keep else mbz
        s[9, k] = o8 if keep else plastic
"""),
    ("""        if sums is not None and bond_j[b] >= p_hi:   # done beforehand: keep its new state
            for f in range(9):
                state[block, f, k] = s[14 + f, k]
""", """        if sums is not None and bond_j[b] >= p_hi:   # done beforehand: it kept its new state
"""),
    ("""        if s[0, k] != 0.0 or intact[b] == 0:
            for f in range(9):   # back to the old state, for the exact kernel
                state[block, f, k] = s[14 + f, k]
""", """        if s[0, k] != 0.0 or intact[b] == 0:   # it kept its old state, for the exact kernel
"""),
]

_FLUSH = """{pad}if sums is not None and ci >= 0:
{pad}    sums[ci, 6] = a0
{pad}    sums[ci, 7] = a1
{pad}    sums[ci, 8] = a2
{pad}    sums[ci, 9] = a3
{pad}    sums[ci, 10] = a4
{pad}    sums[ci, 11] = a5
{pad}    ci = -1
"""
I_SUMS_IN_REGISTERS = [
    ("""    for k in range(m):
        b = b0 + k
        if sums is not None and bond_j[b] >= p_hi:""", """    ci = -1
    a0 = a1 = a2 = a3 = a4 = a5 = 0.0
    for k in range(m):
        b = b0 + k
        if sums is not None and s[0, k] == 0.0 and intact[b] != 0 and bond_j[b] < p_hi:
            i = bond_i[b]
            if i != ci:
""" + _FLUSH.format(pad="                ") + """                ci = i
                a0 = sums[i, 6]
                a1 = sums[i, 7]
                a2 = sums[i, 8]
                a3 = sums[i, 9]
                a4 = sums[i, 10]
                a5 = sums[i, 11]
            a0 -= s[23, k]
            a1 -= s[24, k]
            a2 -= s[25, k]
            a3 += s[26, k]
            a4 += s[27, k]
            a5 += s[28, k]
            scatter_j(bond_j[b], 6, s[23, k], s[24, k], s[25, k], s[29, k], s[30, k], s[31, k], sums)
            continue
""" + _FLUSH.format(pad="        ") + """        if sums is not None and bond_j[b] >= p_hi:"""),
    ("""            torque_j[b, c] = s[29 + c, k]
""", """            torque_j[b, c] = s[29 + c, k]
""" + _FLUSH.format(pad="    ")),
]

VARIANTS = {
    "control": [],
    "gather_unrolled": [GATHER],
    "state_in_place": STATE_IN_PLACE,
    "i_sums_in_registers": I_SUMS_IN_REGISTERS,
}


def edited(func, edits, name_map):
    """The source of func with each (old, new) edit applied once (old must occur exactly once) and the
    names in name_map replaced; without numba's cache (the code is compiled from a string)."""
    src = textwrap.dedent(inspect.getsource(func)).replace("cache=True, ", "")
    for old, new in edits:
        if src.count(old) != 1:
            raise SystemExit(f"bench_bond_variants: {func.__name__} has changed: the text to edit occurs "
                             f"{src.count(old)} times:\n{old}")
        src = src.replace(old, new)
    for a, b in name_map.items():
        src = src.replace(a, b)
    return src


def build(variant):
    """bond_chunk of the variant (a compiled function with bond_chunk's signature)."""
    names = {"def bond_block(": "def bond_block_v(", "        bond_block(blk,": "        bond_block_v(blk,",
             "def bond_chunk(": "def bond_chunk_v("}
    namespace = dict(vars(bonds))
    namespace["scatter_j"] = contacts.scatter_j
    exec(edited(bonds.bond_block, VARIANTS[variant], names), namespace)   # noqa: S102 (our own source)
    exec(edited(bonds.bond_chunk, [], names), namespace)                   # noqa: S102
    return namespace["bond_chunk_v"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pot", required=True)
    ap.add_argument("--params", required=True)
    ap.add_argument("--rounds", type=int, default=21)
    ap.add_argument("--calls", type=int, default=100)
    ap.add_argument("--json", help="also write the lines, as one JSON list, to this file")
    a = ap.parse_args()
    numba.set_num_threads(1)
    sim = default_pot_into_the_drop(a.pot, a.params)
    bp = sim.bond_law._asdict()
    kn, kt, ktw, kb, ia, eb, et = bonds.bond_constants(bp["normal_stiffness"], bp["shear_stiffness"], bp["radius"],
                                                       sim.dt)
    yf = bonds.bond_yield_force(float(bp["compressive_strength"]), ia)
    nb, n = sim.bond_i.size, sim.n
    consts = (kn, kt, ktw, kb, ia, eb, et, float(bp["normal_strength"]), float(bp["shear_strength"]), yf,
              float(bp["unloading_stiffness_ratio"]), sim.dt, sim.step)

    def fresh():
        return dict(intact=sim.intact.copy(), state=sim.bond_state.copy(), broken_at=sim.broken_at.copy(),
                    force_j=np.zeros((nb, 3)), torque_i=np.zeros((nb, 3)), torque_j=np.zeros((nb, 3)),
                    sums=np.zeros((n, 12)))

    def caller(chunk):
        def call(d):
            chunk(0, n, 0, nb, sim.x, sim.v, sim.w, sim.radius, sim.bond_i, sim.bond_j, sim.bond_start,
                  sim.bond_index, d["intact"], d["state"], *consts, d["broken_at"], d["force_j"], d["torque_i"],
                  d["torque_j"], d["sums"])
        return call

    def timed(call):
        d = fresh()
        t = time.perf_counter()
        for _ in range(a.calls):
            d["sums"][:] = 0.0
            call(d)
        return (time.perf_counter() - t) / a.calls / nb * 1e9

    today = caller(bonds.bond_chunk)
    lines = []
    for variant in VARIANTS:
        call = caller(build(variant))
        ref, got = fresh(), fresh()
        today(ref)
        call(got)
        equal = {k: bool(np.array_equal(ref[k], got[k])) for k in ("state", "intact", "broken_at", "sums")}
        line = {"variant": variant, "bonds": int(nb), "bitwise_equal": equal}
        if all(equal.values()):
            t_today, t_variant = [], []
            for rnd in range(a.rounds):
                pair = ((today, t_today), (call, t_variant))
                for c, acc in (pair if rnd % 2 == 0 else pair[::-1]):
                    acc.append(timed(c))
            ratios = np.array(t_variant) / np.array(t_today)
            line.update(rounds=a.rounds, ratio_median=round(float(np.median(ratios)), 3),
                        ratio_min=round(float(ratios.min()), 3), ratio_max=round(float(ratios.max()), 3),
                        today_ns_per_bond_best=round(min(t_today), 1),
                        variant_ns_per_bond_best=round(min(t_variant), 1))
        print(json.dumps(line), flush=True)
        lines.append(line)
    if a.json:
        Path(a.json).write_text(json.dumps(lines, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
