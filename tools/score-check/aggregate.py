#!/usr/bin/env python3
"""Independent check of the aggregates of `sweep --physics` and `compare`: recomputes every
row's figures (`stats`, docs/sharding.md "File formats") from the per-run summaries of a part
file, and compares them with the table.

    cornerbot sweep --physics --runs 2 --shard 0/1 --json part.json     # the per-run figures
    cornerbot merge part.json --json table.json                         # the table
    python3 tools/score-check/aggregate.py part.json table.json

Several part files of one sweep may be given (`part-*.json table.json`, the table last). With
`--runs-dir DIR` each summary of the parts whose run folder `DIR/JOB` exists (written by
`cornerbot run SCENARIO --seed SEED --noise NOISE --out DIR/JOB`) is also compared with that
run's result.json. Exit status: 0 all agree, 1 some figure disagrees, 2 unreadable input.

What "the documented aggregate" is, per figure (docs/sharding.md, `PhysicsStats`):
- counts, detected, correct_detections, spurious, missed, accepted: sums over the group's runs;
- percent_correct, percent_false_alarm: of the runs; percent_correct_ci95: the 95 % Wilson
  score interval (README "totals with 95 % Wilson intervals");
- precision = Σ correct / Σ detected, recall = Σ correct / Σ (correct + missed) (pooled over
  the group's corners; 1 when the denominator is 0);
- odometry_error_per_m: RMS over every scored edge of the group (pooled: each run weighs by its
  edges); odometry_bias_per_m: the mean over the same edges; turn_error_rms_deg: RMS over every
  scored turn (these two poolings are not spelt out in the docs; see README.md here);
- drift_per_m: mean over runs of final_drift_m / distance_m;
- mean_time_to_close_s, mean_distance_to_close_m: means over the correct closings (null if none);
- wall_contacts_per_run, contact_time_per_run_s, mean_time_s, mean_distance_m: means over runs.
"""

import argparse
import json
import math
import os
import sys

Z95 = 1.959963984540054


def wilson(k, n):
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    z2 = Z95 * Z95
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def stats(runs):
    """The documented aggregates of a group of PhysicsRunSummary objects."""
    n = len(runs)
    counts = {"correct": 0, "incorrect": 0, "not_made": 0, "undecided": 0}
    key = {"correct": "correct", "incorrect_accepted": "incorrect",
           "correct_never_made": "not_made", "undecided": "undecided"}
    for r in runs:
        counts[key[r["outcome"]]] += 1
    det = sum(r["detection"]["detected"] for r in runs)
    cor = sum(r["detection"]["correct"] for r in runs)
    spu = sum(r["detection"]["spurious"] for r in runs)
    mis = sum(r["detection"]["missed"] for r in runs)
    edges = sum(r["edges"]["edges"] for r in runs)
    turns = sum(r["edges"]["turns"] for r in runs)
    # Each run's mean and RMS over its edges, pooled back into sums over every edge.
    rel_sum = sum(r["edges"]["mean_relative"] * r["edges"]["edges"] for r in runs)
    rel_sq = sum(r["edges"]["rms_relative"] ** 2 * r["edges"]["edges"] for r in runs)
    turn_sq = sum(r["edges"]["turn_rms_deg"] ** 2 * r["edges"]["turns"] for r in runs)
    drifts = [r["final_drift_m"] / r["distance_m"] for r in runs
              if r["final_drift_m"] is not None and r["distance_m"] > 0]
    closes = [r for r in runs if r["outcome"] == "correct" and r["accepted_time_s"] is not None]
    lo, hi = wilson(counts["correct"], n)

    def mean(xs):
        return sum(xs) / len(xs) if xs else None

    return {
        "runs": n,
        "counts": counts,
        "percent_correct": 100.0 * counts["correct"] / n if n else 0.0,
        "percent_correct_ci95": [100.0 * lo, 100.0 * hi],
        "percent_false_alarm": 100.0 * counts["incorrect"] / n if n else 0.0,
        "detected": det,
        "correct_detections": cor,
        "spurious": spu,
        "missed": mis,
        "precision": cor / det if det else 1.0,
        "recall": cor / (cor + mis) if cor + mis else 1.0,
        "odometry_error_per_m": math.sqrt(rel_sq / edges) if edges else 0.0,
        "odometry_bias_per_m": rel_sum / edges if edges else 0.0,
        "turn_error_rms_deg": math.sqrt(turn_sq / turns) if turns else 0.0,
        "drift_per_m": mean(drifts),
        "accepted": sum(1 for r in runs if r["accepted_time_s"] is not None),
        "mean_time_to_close_s": mean([r["accepted_time_s"] for r in closes]),
        "mean_distance_to_close_m": mean([r["accepted_distance_m"] for r in closes]),
        "wall_contacts_per_run": sum(r["wall_contacts"] for r in runs) / n if n else 0.0,
        "contact_time_per_run_s": sum(r["contact_time_s"] for r in runs) / n if n else 0.0,
        "mean_time_s": sum(r["time_s"] for r in runs) / n if n else 0.0,
        "mean_distance_m": sum(r["distance_m"] for r in runs) / n if n else 0.0,
    }


def close(a, b):
    """Equal, or floats equal to 1e-9 relative (the table sums in another order than we do)."""
    if isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            return a is None and b is None
        return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(close(a[k], b[k]) for k in a)
    return a == b


def compare_stats(label, mine, theirs, out):
    bad = 0
    for k, v in mine.items():
        if k not in theirs:
            out.append(f"FAIL {label}.{k}: missing from the table")
            bad += 1
        elif not close(v, theirs[k]):
            out.append(f"FAIL {label}.{k}: recomputed {v}, table {theirs[k]}")
            bad += 1
    for k in theirs:
        if k not in mine:
            out.append(f"note {label}.{k}: in the table, not checked (undocumented)")
    return bad


# Summary fields that are result.json fields of the same name (docs/sharding.md).
SAME_AS_RESULT = ["seed", "outcome", "end", "detection", "edges", "wall_contacts",
                  "contact_time_s", "time_s", "distance_m", "laps"]


def compare_run(job, summary, res, out):
    bad = 0
    for k in SAME_AS_RESULT:
        if not close(summary[k], res[k]):
            out.append(f"FAIL job {job}: {k}: part {summary[k]}, result.json {res[k]}")
            bad += 1
    acc = res["accepted"]
    for k, rk in (("accepted_time_s", "time_s"), ("accepted_distance_m", "distance_m")):
        want = acc[rk] if acc else None
        if not close(summary[k], want):
            out.append(f"FAIL job {job}: {k}: part {summary[k]}, result.json accepted.{rk} {want}")
            bad += 1
    traj = res["trajectory"]
    drift = math.hypot(traj[-1]["truth"]["x"] - traj[-1]["odometry"]["x"],
                       traj[-1]["truth"]["y"] - traj[-1]["odometry"]["y"]) if traj else None
    if not close(summary["final_drift_m"], drift):
        out.append(f"FAIL job {job}: final_drift_m: part {summary['final_drift_m']}, "
                   f"result.json's last trajectory sample {drift}")
        bad += 1
    return bad


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise SystemExit(f"aggregate: {path}: cannot read: {e.strerror}")
    except ValueError as e:
        raise SystemExit(f"aggregate: {path}: not JSON: {e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("parts", nargs="+", help="part files, then the table (merge --json) last")
    ap.add_argument("--runs-dir", help="folders DIR/JOB of `cornerbot run` results to compare")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args(argv)
    if len(args.parts) < 2:
        ap.error("give at least one part file and the table")
    try:
        parts = [load(p) for p in args.parts[:-1]]
        table = load(args.parts[-1])
    except SystemExit as e:
        print(e, file=sys.stderr)
        return 2
    kind = parts[0].get("kind")
    if kind not in ("physics_sweep", "compare") or any(p.get("kind") != kind for p in parts):
        print(f"aggregate: want part files of one `sweep --physics` or `compare`, got kinds "
              f"{[p.get('kind') for p in parts]}", file=sys.stderr)
        return 2
    jobs = {}
    for p in parts:
        for r in p["runs"]:
            jobs[r["job"]] = r["summary"]
    total = parts[0]["total_jobs"]
    if sorted(jobs) != list(range(total)):
        print(f"aggregate: the parts hold {len(jobs)} of {total} jobs", file=sys.stderr)
        return 2
    header = parts[0]["header"]
    k, noises = header["runs"], header["noises"]
    names = [s["name"] for s in header["scenarios"]]
    m = len(noises)
    # A sweep of several variants runs the whole table once per variant (`variants`).
    variants = header.get("variants") or [None]
    block = len(names) * m * k

    def cell(s, p, v=0):
        # Jobs are laid out (variant →) scenario → noise → run (docs/sharding.md).
        return [jobs[v * block + (s * m + p) * k + r] for r in range(k)]

    def of(group):
        v = variants.index(group.get("variant"))
        return v, "" if variants == [None] else f"variant {variants[v]}, "

    out, bad, groups = [], 0, 0
    if kind == "physics_sweep":
        for c in table["cells"]:
            (v, label), s, p = of(c), names.index(c["scenario"]), noises.index(c["noise"])
            bad += compare_stats(f"cell {label}{c['scenario']} × {c['noise']}",
                                 stats(cell(s, p, v)), c["stats"], out)
            groups += 1
        for t in table["scenario_totals"]:
            (v, label), s = of(t), names.index(t["name"])
            runs = [r for p in range(m) for r in cell(s, p, v)]
            bad += compare_stats(f"scenario {label}{t['name']}", stats(runs), t["stats"], out)
            groups += 1
        for t in table["noise_totals"]:
            (v, label), p = of(t), noises.index(t["name"])
            runs = [r for s in range(len(names)) for r in cell(s, p, v)]
            bad += compare_stats(f"noise {label}{t['name']}", stats(runs), t["stats"], out)
            groups += 1
        for t in table.get("variant_totals", []):
            v, _ = of(t)
            runs = [jobs[j] for j in range(v * block, (v + 1) * block)]
            bad += compare_stats(f"variant {t['name']}", stats(runs), t["stats"], out)
            groups += 1
        bad += compare_stats("overall", stats([jobs[j] for j in range(total)]),
                             table["overall"], out)
        groups += 1
    else:
        for row in table["rows"]:
            (v, label), p = of(row), noises.index(row["noise"])
            bad += compare_stats(f"row {label}{row['noise']}", stats(cell(0, p, v)),
                                 row["stats"], out)
            groups += 1
    if kind == "compare":
        for t in table.get("variant_totals", []):
            v, _ = of(t)
            runs = [jobs[j] for j in range(v * block, (v + 1) * block)]
            bad += compare_stats(f"variant {t['name']}", stats(runs), t["stats"], out)
            groups += 1
    runs_checked = 0
    if args.runs_dir:
        for job, summary in sorted(jobs.items()):
            path = os.path.join(args.runs_dir, str(job), "result.json")
            if os.path.exists(path):
                bad += compare_run(job, summary, load(path), out)
                runs_checked += 1
    for line in out:
        if line.startswith("FAIL") or args.verbose:
            print(line)
    what = f"{groups} rows of {args.parts[-1]} from {total} runs"
    if args.runs_dir:
        what += f", {runs_checked} run summaries against their result.json"
    if bad:
        print(f"aggregate: {bad} figure(s) disagree ({what})")
        return 1
    print(f"aggregate: every figure agrees ({what})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
