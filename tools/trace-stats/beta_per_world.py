#!/usr/bin/env python3
"""Could a β that depends on the world close the gap? Sec. V-A of the paper suggests raising β in
self-similar worlds to cut false alarms. This runs the Fig. 3 sweep (`cornerbot sweep`) once per β
of a grid and tabulates, per world, the share of runs closed correctly (and the false alarms) at
each β; its last rows take, for each world, the β that did best *on these very runs* — the upper
bound of any β policy, self-similarity-based or not, on this sweep (choosing with hindsight
flatters it slightly).

    cargo build --release -p cornerbot
    python3 tools/trace-stats/beta_per_world.py --runs 100
    python3 tools/trace-stats/beta_per_world.py --runs 100 -- --variant printed-bpa --turn-scale 0

Arguments after `--` go to every `cornerbot sweep` (a variant, `--turn-scale`, `--sigma`, worlds;
one variant at a time). Only the Python standard library is needed. Run it from the repository
root.

It prints a Markdown table: one row per β, one column per world and `all` (the sweep's overall
figure), each cell `% correct (% false alarm)`; then `best β per world` (the β that closed the
most runs of that world correctly, the first on a tie) and `with the best β`, the % correct of each
world at its best β, with in `all` their mean (every world has the same number of runs). `mean
entropy (bits)` is the sweep's self-similarity measure per world at the paper's β = 0.99 (or the
grid's β nearest to it; a lower β ends runs sooner, with fewer corners seen), to set against the
best β. `--json FILE` writes every figure. Exit status 2 on bad usage
or when a sweep fails.
"""

import argparse
import json
import subprocess
import sys

from study_args import REPO, default_binary, numbers, positive_int
from study_args import die as _die


def die(msg):
    _die("beta_per_world.py", msg)


def betas(text):
    """Comma separated β values in (0, 1) (an argparse type)."""
    return numbers(text, lambda v: 0 < v < 1, "β values between 0 and 1", "0.9,0.99")


def sweep(binary, beta, runs, seed, extra):
    """One `cornerbot sweep` at β, its JSON."""
    cmd = [binary, "sweep", "--beta", f"{beta:g}", "--runs", str(runs), "--seed", str(seed),
           "--json", "-", "-q"] + extra
    try:
        done = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=REPO)
    except OSError as e:
        die(f"{binary}: cannot run: {e.strerror} (build it: cargo build --release -p cornerbot)")
    except subprocess.CalledProcessError as e:
        die(f"`{' '.join(cmd)}` failed:\n{e.stderr.strip()}")
    result = json.loads(done.stdout)
    if len(result["variants"]) != 1:
        die("give one variant at a time (after --)")
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--betas", type=betas, default=betas("0.5,0.8,0.9,0.95,0.99,0.999,0.9999,0.99999"),
                    help="the β grid, comma separated (default 0.5,0.8,0.9,0.95,0.99,0.999,0.9999,0.99999)")
    ap.add_argument("--runs", type=positive_int, default=10, help="runs a cell (default 10)")
    ap.add_argument("--seed", type=int, default=1, help="sweep seed (default 1)")
    ap.add_argument("--json", metavar="FILE", help="also write every figure as JSON")
    ap.add_argument("--binary", default=default_binary(),
                    help="the cornerbot binary (default: the release build, "
                         "$CARGO_TARGET_DIR or target/, release/cornerbot)")
    ap.add_argument("sweep_args", nargs="*", help="after --: arguments for every `cornerbot sweep`")
    args = ap.parse_args()

    rows = []
    for i, beta in enumerate(args.betas):
        print(f"β = {beta:g} ({i + 1}/{len(args.betas)})", file=sys.stderr)
        result = sweep(args.binary, beta, args.runs, args.seed, args.sweep_args)
        per_world = {t["world"]: t for t in result["world_totals"]}
        rows.append({"beta": beta, "worlds": per_world, "all": result["variant_totals"][0]})
    worlds = list(rows[0]["worlds"])

    def cell(t):
        return f"{t['percent_correct']:.2f} ({t['percent_false_alarm']:.2f})"

    print(f"variant `{rows[0]['all']['variant']}`, {args.runs} runs a cell, seed {args.seed}"
          + (f", `{' '.join(args.sweep_args)}`" if args.sweep_args else "")
          + "; cells: % correct (% false alarm)\n")
    print("| β | " + " | ".join(worlds) + " | all |")
    print("|---:|" + ":---:|" * (len(worlds) + 1))
    for r in rows:
        print(f"| {r['beta']:g} | " + " | ".join(cell(r["worlds"][w]) for w in worlds)
              + f" | {cell(r['all'])} |")
    best = {}
    for w in worlds:
        # The first β of the grid on a tie.
        best[w] = max(rows, key=lambda r: (r["worlds"][w]["percent_correct"], -rows.index(r)))
    mean = sum(best[w]["worlds"][w]["percent_correct"] for w in worlds) / len(worlds)
    print("| best β per world | " + " | ".join(f"{best[w]['beta']:g}" for w in worlds) + " | |")
    print("| with the best β | " + " | ".join(cell(best[w]["worlds"][w]) for w in worlds)
          + f" | **{mean:.2f}** |")
    default = min(rows, key=lambda r: abs(r["beta"] - 0.99))
    print(f"| mean entropy (bits) at β = {default['beta']:g} | "
          + " | ".join(f"{default['worlds'][w]['mean_entropy_bits']:.2f}" for w in worlds) + " | |")

    if args.json:
        out = {
            "runs": args.runs,
            "seed": args.seed,
            "sweep_args": args.sweep_args,
            "rows": [{"beta": r["beta"],
                      "worlds": {w: {k: r["worlds"][w][k] for k in
                                     ("counts", "percent_correct", "percent_false_alarm",
                                      "mean_entropy_bits")} for w in worlds},
                      "all": {k: r["all"][k] for k in ("counts", "percent_correct",
                                                       "percent_false_alarm")}}
                     for r in rows],
            "best": {w: {"beta": best[w]["beta"],
                         "percent_correct": best[w]["worlds"][w]["percent_correct"]}
                     for w in worlds},
            "mean_percent_correct_with_best": mean,
        }
        try:
            with open(args.json, "w") as f:
                json.dump(out, f, indent=1)
                f.write("\n")
        except OSError as e:
            die(f"{args.json}: cannot write: {e.strerror}")


if __name__ == "__main__":
    main()
