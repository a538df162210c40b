#!/usr/bin/env python3
"""How false alarms happen: runs `cornerbot trace` for many seeds and reads the JSON-lines traces.

For each σ%, over seeds 1..N of one world (default the comb, w7-comb), it prints:
- how often the FIRST hypothesis made is a wrong one (its vertex is not physically v_0),
- the outcomes (correct / incorrect_accepted / not made / undecided),
- for the false alarms, the lag: edges from making the wrong hypothesis to accepting it, and
  how the deciding measurement matched: with Φ > 0.97, and how many were decided by that edge
  alone (Φ > 0.99 lifting Bel from below 0.5: with Φ → 1, Algorithm 1 puts nearly all of its mass
  on the hypothesis).

This separates the two factors of the false-alarm rate in Fig. 4's failure mode:
P(wrong hypothesis made before the correct one) x P(it is confirmed before the correct one is made).

    cargo build --release -p cornerbot
    python3 tools/trace-stats/false_alarms.py --sigma 4,10,16 --seeds 100

Only the Python standard library is needed. Run it from the repository root.

It prints a Markdown table, one row per σ%: `runs` (seeds 1..N); `wrong hypothesis made first`,
the share of runs whose first hypothesis is a wrong one; `correct`, `false alarm`, `not made`,
`undecided`, the outcomes in runs (false alarm = incorrect_accepted, not made = correct never
made); `false-alarm lag`, edges from making the wrong hypothesis to accepting it, as
`edges: runs`; `deciding Φ > 0.97`, false alarms whose deciding measurement matched with
Φ > 0.97; `decided by one edge`, false alarms in which that measurement (Φ > 0.99) lifted Bel
from below 0.5. Exit status 2 on bad usage or when a `cornerbot trace` run fails.
"""

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile

from study_args import default_binary, numbers, positive_int
from study_args import die as _die


def die(msg):
    _die("false_alarms.py", msg)


def sigmas(text):
    """Comma separated positive σ% values (an argparse type)."""
    return numbers(text, lambda v: v > 0, "positive σ% values", "4,10,16")


def trace(binary, world, sigma, seed, out_dir):
    path = os.path.join(out_dir, f"t-{sigma}-{seed}.jsonl")
    cmd = [binary, "trace", world, "--sigma", f"{sigma:g}", "--seed", str(seed),
           "--json", path, "--svg", os.path.join(out_dir, "belief.svg")]
    try:
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                       text=True)
    except OSError as e:
        die(f"{binary}: cannot run: {e.strerror}")
    except subprocess.CalledProcessError as e:
        die(f"`{' '.join(cmd)}` failed (exit status {e.returncode}):\n{e.stderr.strip()}")
    return path


def read(path):
    """(true corner of the vertex where each hypothesis was made, in order made; the result;
    for an accepted hypothesis, (raw Φ of its deciding measurement, its Bel before it))."""
    made, result, corner = [], None, None
    bel = {}  # hypothesis -> Bel after the latest belief update
    evidence = []  # (vertex, {hypothesis: raw Φ}, Bel of every hypothesis before it)
    with open(path) as f:
        for line in f:
            e = json.loads(line)
            if e["type"] == "step":
                corner = e["true_corner"]
            elif e["type"] == "mapper":
                ev = e["event"]
                if ev["event"] == "hypothesis_made":
                    made.append(corner)
                elif ev["event"] == "evidence":
                    evidence.append((ev["vertex"], dict(ev["phi_raw"]), dict(bel)))
                elif ev["event"] == "belief":
                    bel = {h["hypothesis"]: h["bel"] for h in ev["hypotheses"]}
            elif e["type"] == "result":
                result = e["result"]
    decided = None
    a = result.get("accepted")
    if a:
        last = [x for x in evidence if x[0] == a["at_vertex"]]
        if last:
            _, phi, before = last[-1]
            h = a["vertex"]  # H_k is named after its vertex v_k
            decided = (phi.get(h, 0.0), before.get(h, 0.0))
    return made, result, decided


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--world", default="w7-comb",
                    help="world name or file, as `cornerbot trace` takes it (default w7-comb)")
    ap.add_argument("--sigma", default=sigmas("4,10,16"), type=sigmas,
                    help="comma separated σ%% values (default 4,10,16)")
    ap.add_argument("--seeds", type=positive_int, default=100,
                    help="runs per σ%% (seeds 1..N, default 100)")
    ap.add_argument("--binary", default=default_binary(),
                    help="the cornerbot binary (default: the release build, "
                         "$CARGO_TARGET_DIR or target/, release/cornerbot)")
    args = ap.parse_args()
    if not os.path.isfile(args.binary):
        die(f"{args.binary}: not found; build it with `cargo build --release -p cornerbot`, "
            f"or name it with --binary")
    header = [
        "| σ% | runs | wrong hypothesis made first | correct | false alarm | not made | undecided | false-alarm lag (edges: runs) | deciding Φ > 0.97 | decided by one edge (Φ > 0.99, Bel < 0.5 before) |",
        "|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for sigma in args.sigma:
            outcomes, lags, wrong_first = collections.Counter(), collections.Counter(), 0
            one_edge, close = 0, 0
            for seed in range(1, args.seeds + 1):
                made, result, decided = read(trace(args.binary, args.world, sigma, seed, tmp))
                # The trace numbers true corners from the start corner, so v_0 is true corner 0.
                wrong_first += bool(made) and made[0] != 0
                outcomes[result["outcome"]] += 1
                if result["outcome"] == "incorrect_accepted":
                    a = result["accepted"]
                    lags[a["at_vertex"] - a["vertex"]] += 1
                    close += bool(decided) and decided[0] > 0.97
                    if decided and decided[0] > 0.99 and decided[1] < 0.5:
                        one_edge += 1
            n = args.seeds
            lag = ", ".join(f"{k}: {v}" for k, v in sorted(lags.items()))
            # Printed with the first row, so that a failed first trace leaves no empty table.
            for line in header:
                print(line)
            header = []
            print(f"| {sigma:g} | {n} | {100 * wrong_first / n:.0f} % | {outcomes['correct']} | "
                  f"{outcomes['incorrect_accepted']} | {outcomes['correct_never_made']} | "
                  f"{outcomes['undecided']} | {lag} | {close} | {one_edge} |")


if __name__ == "__main__":
    main()
