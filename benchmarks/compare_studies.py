"""Two runs of the DEM study, drop by drop: what changed in the results, and in the cost.

    .venv/bin/python benchmarks/compare_studies.py RESULTS_A RESULTS_B

For the drops both RESULTS/dem/runs folders hold (by run id): how many have the same impact force, every-step
peak and contact duration to the bit, the largest relative difference of their restitutions, and the steps,
the drops' own wall seconds (summed, median) and the seconds per step of each.  The README's comparison of
the 2 ms and 0.5 ms separation holds (bda2f33 against 2bd81f6) is from it.  Over each study's own runs:
how many there are, how many computed their drop (a run with ``computed_as`` reuses another's, whose wall
time it carries) and those drops' wall seconds.  Prints one JSON object.
"""
import argparse
import json
import statistics
from pathlib import Path


def summaries(results):
    runs = Path(results) / "dem" / "runs"
    return {p.name: json.loads((p / "summary.json").read_text())
            for p in sorted(runs.iterdir()) if (p / "summary.json").exists()}


def compare(a, b):
    common = sorted(set(a) & set(b))
    if not common:
        raise SystemExit("the two studies have no drop in common")
    same = sum(all(a[r][k] == b[r][k] for k in ("impact_force_N", "peak_force_N", "contact_duration_s"))
               for r in common)
    e_diff = max(abs(a[r]["restitution"] / b[r]["restitution"] - 1.0) for r in common if b[r]["restitution"])

    def cost(s):
        steps = sum(s[r]["steps"] for r in common)
        wall = [s[r]["wall_seconds"] for r in common]
        return {"steps": steps, "wall_seconds_sum": round(sum(wall), 1),
                "wall_seconds_median": round(statistics.median(wall), 2),
                "ms_per_step": round(1e3 * sum(wall) / steps, 3)}

    ca, cb = cost(a), cost(b)

    def computed(s):
        own = [r for r in s.values() if not r.get("computed_as")]
        return {"runs": len(s), "drops_computed": len(own),
                "wall_seconds_of_the_computed_drops": round(sum(r["wall_seconds"] for r in own), 1),
                "steps_of_the_computed_drops": sum(r["steps"] for r in own)}

    return {"study_a": computed(a), "study_b": computed(b),
            "drops_in_common": len(common), "same_forces_and_contact_to_the_bit": same,
            "max_relative_restitution_difference": e_diff, "a": ca, "b": cb,
            "steps_b_over_a": round(cb["steps"] / ca["steps"], 4),
            "wall_b_over_a": round(cb["wall_seconds_sum"] / ca["wall_seconds_sum"], 4)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    args = ap.parse_args()
    print(json.dumps(compare(summaries(args.a), summaries(args.b)), indent=1))


if __name__ == "__main__":
    main()
