#!/usr/bin/env python3
"""A β table from recorded runs, without simulating again: each log is re-evaluated at each β of a
grid (`cornerbot replay LOG --mapper beta=B --json`), and each decision is scored against the true
corners that a simulated run's log keeps (metadata `cornerbot.corner_truth`), as a run at that β
would score itself. This is how β is tuned on logs (issue 5), with the false alarms counted.

    cargo build --release -p cornerbot
    for s in 1 2 3 4 5; do
        target/release/cornerbot run my-comb.ron --seed $s --out out/comb-$s -q
    done
    python3 tools/trace-stats/beta_from_logs.py out/comb-*/run.mcap --betas 0.9,0.99,0.999,0.9999

or record a whole sweep's runs at once (`sweep --physics … --log-dir logs`) and pass `logs/*.mcap`.

A run stops a few corners after it closes its loop, so a β stricter than the one it was recorded
with often decides nothing within its log: such a run is counted as `cut short`, not as undecided.
To judge stricter βs, record with `--mapper beta=0.9999999` (`run`, `compare`; `--beta 0.9999999`
on `sweep --physics`) or `mapper: (beta: 0.9999999)` in the scenario, so that every run goes on to
its lap limit. A run stopped by Ctrl-C before its limits that decides nothing within
its log counts as `cut short` too. Logs without the corner matching (a board run, a log cut short by a
kill, a log older than the record) are counted as `unscored`; a damaged one (a run killed
mid-write) is read in part, as `cornerbot replay` reads it, and named under the table.

Arguments after `--` are more mapper settings for every re-evaluation (`eta=renormalised`,
`variant=printed-bpa`, …; each becomes a `--mapper`). Only the Python standard library is needed.

It prints a Markdown table, one row per β: runs, correct, false alarms, correct never made,
undecided, cut short, unscored, and % correct of the scored runs that were not cut short.
`--json FILE` writes every figure, and each log's outcome per β. Exit status 2 on bad usage or
when a re-evaluation fails.
"""

import argparse
import json
import os
import subprocess
import sys

from study_args import default_binary, numbers
from study_args import die as _die

OUTCOMES = ["correct", "incorrect_accepted", "correct_never_made", "undecided"]
COLUMNS = OUTCOMES + ["cut_short", "unscored"]


def die(msg):
    _die("beta_from_logs.py", msg)


def betas(text):
    """Comma separated β values in (0, 1) (an argparse type)."""
    return numbers(text, lambda v: 0 < v < 1, "β values between 0 and 1", "0.9,0.99")


def reevaluate(binary, log, beta, extra):
    """`cornerbot replay LOG --mapper beta=B … --json`: the report, and the damage (None, or
    replay's message) of a log that replay could read only in part (a run killed mid-write)."""
    cmd = [binary, "replay", log, "--mapper", f"beta={beta:g}"]
    for setting in extra:
        cmd += ["--mapper", setting]
    cmd.append("--json")
    try:
        # From the caller's folder, as LOG and --binary were given (not the repository's).
        done = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        die(f"{binary}: cannot run: {e.strerror} (build it: cargo build --release -p cornerbot)")
    if done.returncode != 0:
        # A damaged log's readable part is still reported (docs/json-outputs.md): count it.
        try:
            report = json.loads(done.stdout)
            return report["partial"]["reevaluation"], report["damage"]["error"]
        except (ValueError, KeyError, TypeError):
            die(f"`{' '.join(cmd)}` failed:\n{done.stderr.strip()}")
    return json.loads(done.stdout), None


def category(report):
    """What one re-evaluation counts as (one of COLUMNS)."""
    if report.get("reevaluated_outcome") is None:
        return "unscored"
    # Ends after its own acceptance, or was stopped (Ctrl-C) before a limit: either way a later
    # decision cannot be seen in the log.
    if (report.get("recording_ends_after_acceptance") is not None
            or report.get("recording_stopped")):
        return "cut_short"
    return report["reevaluated_outcome"]


def main(argv=None):
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog="Arguments after -- are more mapper settings for every re-evaluation "
               "(KEY=VALUE, as for `cornerbot replay --mapper`).")
    ap.add_argument("logs", nargs="+", help="MCAP logs of `cornerbot run`")
    ap.add_argument("--betas", type=betas, default=betas("0.9,0.99,0.999,0.9999"),
                    help="β values to try (default 0.9,0.99,0.999,0.9999)")
    ap.add_argument("--binary", default=default_binary(),
                    help="the cornerbot program (default: the release build)")
    ap.add_argument("--json", help="write every figure to this file")
    if argv is None:
        argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        cut = argv.index("--")
        argv, extra = argv[:cut], argv[cut + 1:]
    args = ap.parse_args(argv)
    for setting in extra:
        if "=" not in setting or setting.split("=", 1)[0].strip() == "beta":
            die(f"after --: {setting!r}: want mapper settings KEY=VALUE other than beta "
                "(β is the grid: --betas)")
    for log in args.logs:
        if os.path.isdir(log):
            die(f"{log}: a folder; give the log in it (e.g. {os.path.join(log, 'run.mcap')})")
        if not os.path.isfile(log):
            die(f"{log}: no such file")
    # Before the re-evaluations, not after them.
    if args.json and not os.path.isdir(os.path.dirname(args.json) or "."):
        die(f"{args.json}: cannot write: its folder does not exist")

    rows = []
    damaged = {}
    for beta in args.betas:
        counts = dict.fromkeys(COLUMNS, 0)
        runs = []
        for log in args.logs:
            report, damage = reevaluate(args.binary, log, beta, extra)
            if damage is not None:
                damaged.setdefault(log, damage)
            c = category(report)
            counts[c] += 1
            runs.append({"log": log, "category": c, "damage": damage,
                         "accepted_vertex": report["reevaluated"]["accepted_vertex"]})
        judged = sum(counts[o] for o in OUTCOMES)
        rows.append({
            "beta": beta,
            "runs": len(args.logs),
            "counts": counts,
            "percent_correct": 100.0 * counts["correct"] / judged if judged else None,
            "percent_false_alarm":
                100.0 * counts["incorrect_accepted"] / judged if judged else None,
            "per_log": runs,
        })

    print("| β | runs | correct | false alarm | never made | undecided | cut short | unscored "
          "| % correct |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        c = r["counts"]
        pct = "–" if r["percent_correct"] is None else f"{r['percent_correct']:.1f}"
        print(f"| {r['beta']:g} | {r['runs']} | {c['correct']} | {c['incorrect_accepted']} | "
              f"{c['correct_never_made']} | {c['undecided']} | {c['cut_short']} | "
              f"{c['unscored']} | {pct} |")
    if any(r["counts"]["cut_short"] for r in rows):
        print("\ncut short: the log ends before that β decided (a run stops a few corners after "
              "its own acceptance, or was stopped by Ctrl-C); record with "
              "`--mapper beta=0.9999999` (`--beta` on `sweep --physics`) to judge it")
    if any(r["counts"]["unscored"] for r in rows):
        print("\nunscored: the log holds no corner matching (not a simulated `cornerbot run`, "
              "or cut short by a kill)")
    if damaged:
        print(f"\ndamaged: {len(damaged)} log(s) read in part, as `cornerbot replay` reads them "
              "(`cornerbot recover` keeps their whole chunks):")
        for log, damage in damaged.items():
            print(f"- {damage}")
    if args.json:
        try:
            with open(args.json, "w", encoding="utf-8") as f:
                json.dump({"betas": args.betas, "mapper": extra, "rows": rows}, f, indent=1)
        except OSError as e:
            die(f"{args.json}: cannot write: {e.strerror}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
