#!/usr/bin/env python3
"""How false alarms happen: runs `cornerbot trace` for many seeds and reads the JSON-lines traces.

For each σ%, over seeds 1..N of one world (default the comb, w7-comb), it prints:
- how often the FIRST hypothesis made is a wrong one (its vertex is not physically v_0),
- the outcomes (correct / incorrect_accepted / not made / undecided),
- for the false alarms, the lag: edges from making the wrong hypothesis to accepting it, and how
  how the deciding measurement matched: with Φ > 0.97, and how many were decided by that edge
  alone (Φ > 0.99 lifting Bel from below 0.5: with Φ → 1, Algorithm 1 puts nearly all of its mass
  on the hypothesis).

This separates the two factors of the false-alarm rate in Fig. 4's failure mode:
P(wrong hypothesis made before the correct one) x P(it is confirmed before the correct one is made).

    cargo build --release -p cornerbot
    python3 tools/trace-stats/false_alarms.py --sigma 4,10,16 --seeds 100

Only the Python standard library is needed. Run it from the repository root.
"""

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile


def trace(binary, world, sigma, seed, out_dir):
    path = os.path.join(out_dir, f"t-{sigma}-{seed}.jsonl")
    subprocess.run(
        [binary, "trace", world, "--sigma", str(sigma), "--seed", str(seed),
         "--json", path, "--svg", os.path.join(out_dir, "belief.svg")],
        check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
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
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="w7-comb")
    ap.add_argument("--sigma", default="4,10,16", help="comma separated σ%% values")
    ap.add_argument("--seeds", type=int, default=100, help="runs per σ%% (seeds 1..N)")
    ap.add_argument("--binary", default="target/release/cornerbot")
    args = ap.parse_args()
    if not os.path.exists(args.binary):
        sys.exit(f"{args.binary}: not found; build it with `cargo build --release -p cornerbot`")
    print("| σ% | runs | wrong hypothesis made first | correct | false alarm | not made | undecided | false-alarm lag (edges: runs) | deciding Φ > 0.97 | decided by one edge (Φ > 0.99, Bel < 0.5 before) |")
    print("|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for sigma in [float(s) for s in args.sigma.split(",")]:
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
            print(f"| {sigma:g} | {n} | {100 * wrong_first / n:.0f} % | {outcomes['correct']} | "
                  f"{outcomes['incorrect_accepted']} | {outcomes['correct_never_made']} | "
                  f"{outcomes['undecided']} | {lag} | {close} | {one_edge} |")


if __name__ == "__main__":
    main()
