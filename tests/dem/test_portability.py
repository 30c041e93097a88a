"""Results do not depend on which BLAS kernel or numpy SIMD path the CPU selects.

numpy's OpenBLAS picks its kernels by CPU (SkylakeX with AVX-512, Haswell/Zen with AVX2, Prescott with
SSE3), and numpy dispatches some ufuncs to AVX2 or AVX-512 code.  Before issue 14 the wall normals went
through the BLAS dot product (``np.linalg.norm``): one ulp apart between an Intel AVX-512 and an AMD AVX2
machine, so seed 0 of the paper's pot had 17 441 bonds here and 17 454 there.  Each variant below runs
in its own process (the variables are read at start-up): a coarse pot is packed and dropped, and the
state must be bitwise the same in all of them.
"""
import json
import os
import platform
import subprocess
import sys

import pytest

SCRIPT = r"""
import hashlib, json, sys
import numpy as np
import dem
from potcal.model.drop import PAPER_OPTIMUM, run_drop
from potcal.model.pot import build_pot, read_pot
build_pot(sys.argv[1], n_particles=150, seed=5, bond_table=False)
x, r, info = read_pot(sys.argv[1])
res = run_drop(sys.argv[1], dict(PAPER_OPTIMUM), 0.05, scale_bond_radius=True, rayleigh_fraction=0.05,
               after_contact=0.002)
h = hashlib.sha1(x.tobytes())
h.update(np.float64(res.summary["peak_force_N"]).tobytes())
h.update(res.history.to_numpy(dtype=float).tobytes())
print(json.dumps({"sha1": h.hexdigest(), "peak": res.summary["peak_force_N"]}))
"""


def _cpu_flags():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def _variants():
    flags = _cpu_flags()
    out = {"host": {}, "blas-prescott": {"OPENBLAS_CORETYPE": "Prescott"}}
    if {"avx2", "fma"} <= flags:
        out["blas-haswell"] = {"OPENBLAS_CORETYPE": "Haswell"}
    if "avx512f" in flags:
        out["blas-skylakex"] = {"OPENBLAS_CORETYPE": "SkylakeX"}
        out["numpy-no-avx512"] = {"NPY_DISABLE_CPU_FEATURES":
                                  "AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"}
    if "avx2" in flags:
        out["numpy-no-avx2"] = {"NPY_DISABLE_CPU_FEATURES": "AVX2 FMA3 AVX512F AVX512CD AVX512_SKX "
                                "AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"}
    return out


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="the kernel names are x86-64's")
def test_pack_and_drop_are_bitwise_the_same_under_other_cpu_kernels(tmp_path):
    results = {}
    for name, extra in _variants().items():
        env = {k: v for k, v in os.environ.items()
               if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
        env.update(extra)
        run = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / name)], env=env, capture_output=True, text=True,
                             timeout=600)
        assert run.returncode == 0, f"{name}: {run.stderr[-2000:]}"
        results[name] = json.loads(run.stdout.strip().splitlines()[-1])
    assert len(results) >= 2
    assert len({r["sha1"] for r in results.values()}) == 1, results
    assert results["host"]["peak"] > 0
