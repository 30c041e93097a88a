"""Today's engine against itself at another commit, paired: both run at the same time, one per core.

On a shared machine whose speed changes from minute to minute, two runs one after the other can
differ by 20 % with the same code.  Here, in each round, today's code and the code at COMMIT run
the same bench_cluster.py variant at once, each pinned to its own core with one thread, so that
both meet the same load; the cores are swapped every round (one core may be busier than the
other).  Each side runs --repeat times in its process and keeps its best; the figure is the
per-round ratio today / COMMIT, reported as its median, lowest and highest over --rounds, and
balanced for the cores: the geometric mean of the mean ratio with today on core 0 and the mean
ratio with today on core 1 (a core that is faster than the other by some factor favours each
side in half the rounds, and the factor cancels).

    .venv/bin/python benchmarks/dem/bench_paired.py --at COMMIT [--variant settle] [--rounds 6]
                                                    [--repeat 3] [--steps 5000] [--cold] [--json FILE]

--cold measures the cold compile instead: each side, each round, starts on an empty numba cache
and runs once; the figure is its set-up time with the compile (``setup_seconds``), and the ratio
today / COMMIT of that time (below 1: today compiles faster).

The code at COMMIT runs from a detached worktree in a temporary folder (its own src/ and
bench_cluster.py, its own numba cache; compiled once, before the first round).  Needs two cores.
"""
import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_peers import worktree_at  # noqa: E402

# runs in the side's own interpreter: (particle-steps per second, set-up seconds) of `repeat` runs
SIDE = """
import json, sys
sys.path.insert(0, sys.argv[1])
from bench_cluster import scenario
from dem import run_scenario
variant, steps, repeat = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
runs = [run_scenario(scenario(variant == "bonded", steps, 1, settle=variant == "settle")).summary
        for _ in range(repeat)]
print(json.dumps([[s["particle_steps_per_second"], s["setup_seconds"]] for s in runs]))
"""


def side(tree, core, variant, steps, repeat, cache=None):
    """Start one side: the bench in `tree` (its src/ and its numba cache, or `cache`), pinned to
    `core`."""
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1",
               PYTHONPATH=str(tree / "src"), NUMBA_CACHE_DIR=str(cache or tree / ".numba-cache"))
    cmd = ["taskset", "-c", str(core), sys.executable, "-c", SIDE,
           str(tree / "benchmarks" / "dem"), variant, str(steps), str(repeat)]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc, label, cold=False):
    """The side's figure: its best particle-steps per second, or (cold) its set-up seconds."""
    out, err = proc.communicate()
    if proc.returncode != 0:
        raise RuntimeError(f"{label} failed (exit {proc.returncode}): {err[-800:]}")
    runs = json.loads(out.strip().splitlines()[-1])
    return runs[0][1] if cold else max(rate for rate, _ in runs)


def paired_ratios(today, before, variant, rounds, repeat, steps, cold=False, work=None):
    """Per-round (today's, before's) figure (best particle-steps per second, or with cold the
    set-up seconds on an empty cache), cores swapped each round."""
    if cold:
        repeat = 1
    else:
        for tree in (today, before):   # compile (and check) each side once, outside the rounds
            finish(side(tree, 0, variant, 10, 1), f"warm-up in {tree}")
    rows = []
    for r in range(rounds):
        core_today = r % 2
        caches = [Path(tempfile.mkdtemp(prefix="cache-", dir=work)) if cold else None
                  for _ in range(2)]
        a = side(today, core_today, variant, steps, repeat, caches[0])
        b = side(before, 1 - core_today, variant, steps, repeat, caches[1])
        row = {"round": r, "today_core": core_today, "today": finish(a, "today", cold),
               "before": finish(b, "before", cold)}
        for c in caches:
            if c is not None:
                shutil.rmtree(c, ignore_errors=True)
        row["ratio"] = row["today"] / row["before"]
        print(json.dumps(row), flush=True)
        rows.append(row)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--at", required=True, metavar="COMMIT", help="the code to compare with")
    ap.add_argument("--variant", choices=["hertz", "settle", "bonded"], default="settle")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--cold", action="store_true",
                    help="compare the cold compile (set-up seconds on an empty cache) instead")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    if args.rounds < 2:
        sys.exit("--rounds must be at least 2 (one with today on each core)")
    if (os.cpu_count() or 1) < 2:
        sys.exit("bench_paired.py needs two cores (one per side)")
    work = Path(tempfile.mkdtemp(prefix="paired-"))
    root, tree, short = worktree_at(args.at, work)
    try:
        rows = paired_ratios(root, tree, args.variant, args.rounds, args.repeat, args.steps,
                             args.cold, work)
    finally:
        subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(tree)],
                       check=False)
        shutil.rmtree(work, ignore_errors=True)
    ratios = [row["ratio"] for row in rows]
    by_core = [statistics.mean(row["ratio"] for row in rows if row["today_core"] == c) for c in (0, 1)]
    balanced = math.sqrt(by_core[0] * by_core[1])
    unit = "set-up seconds with the cold compile" if args.cold else "particle-steps/s"
    pick = min if args.cold else max
    summary = {"variant": args.variant, "at": short, "figure": unit, "rounds": args.rounds, "repeat": args.repeat,
               "steps": args.steps, "ratio_median": round(statistics.median(ratios), 3),
               "ratio_core_balanced": round(balanced, 3),
               "ratio_mean_today_on_core": [round(r, 3) for r in by_core],
               "ratio_min": round(min(ratios), 3), "ratio_max": round(max(ratios), 3),
               "today_best": pick(row["today"] for row in rows),
               "before_best": pick(row["before"] for row in rows), "rounds_detail": rows}
    print(f"\n{args.variant}: today / {short}, {args.rounds} paired rounds: balanced for the cores "
          f"{balanced:.3f} (today on core 0: {by_core[0]:.3f}, on core 1: {by_core[1]:.3f}); median "
          f"{summary['ratio_median']:.3f} (lowest {summary['ratio_min']:.3f}, highest "
          f"{summary['ratio_max']:.3f}); best {summary['today_best']:.3g} against "
          f"{summary['before_best']:.3g} {unit}")
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=1) + "\n")


if __name__ == "__main__":
    main()
