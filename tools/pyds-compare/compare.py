#!/usr/bin/env python3
"""Side-by-side comparison of cornerbot's Dempster-Shafer engine (`mapper::dempster`) with
pyds (PyPI `py-dempster-shafer`, module `pyds`).

For every frame size |Θ| in --frames and every kind of input (dense: every non-empty subset
focal, as Algorithm 1 produces; sparse: --sparse-focal focal elements including Θ), the script
draws two random masses from a seeded generator, combines them with Dempster's rule in pyds
(`MassFunction.combine_conjunctive`, normalised) and in cornerbot (`Mass::combine`, through the
`ds_combine` example, which times many repetitions in-process so that start-up is not counted),
checks that the two results agree (max |Δm| over all subsets < 1e-9, and the conflict K for
|Θ| <= --conflict-check-max), and prints the times and their ratio.

Columns: |Θ| and kind of the case; |F1|x|F2|, the focal elements of the two inputs; pyds, its
time per combination; cornerbot, ours (fastest of 5 in-process batches); path, the engine's
algorithm for the case; ratio, pyds time / cornerbot time; max|Δm|, the largest difference
between the two results over all subsets; |ΔK|, the difference in the conflict K (nan: not
checked, |Θ| > --conflict-check-max).

Exit status 1 if any case disagrees, 2 on bad usage, a missing prerequisite (pyds, cargo) or a
failed ds_combine.
"""

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time

TOL = 1e-9
# `mapper::dempster::MAX_FRAME`: the engine refuses larger frames.
MAX_FRAME = 20
KINDS = ("dense", "sparse")
MassFunction = None  # pyds.MassFunction, imported in main() so that --help works without pyds
REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def die(msg):
    """A usage or environment problem, not a disagreement: exit status 2."""
    print(f"compare.py: {msg}", file=sys.stderr)
    sys.exit(2)


def random_dense(rng, n):
    """Every non-empty subset gets a uniform random weight, normalised."""
    w = [rng.random() for _ in range(1, 1 << n)]
    s = sum(w)
    return [[a, x / s] for a, x in zip(range(1, 1 << n), w)]


def random_sparse(rng, n, k):
    """k distinct focal elements (Θ among them, so the combination never totally conflicts)."""
    theta = (1 << n) - 1
    k = min(k, theta)
    sets = [theta]
    while len(sets) < k:
        a = rng.randrange(1, theta + 1)
        if a not in sets:
            sets.append(a)
    w = [rng.random() + 0.01 for _ in sets]
    s = sum(w)
    return [[a, x / s] for a, x in sorted(zip(sets, w))]


def to_pyds(n, focal):
    return MassFunction({frozenset(i for i in range(n) if a >> i & 1): m for a, m in focal})


def set_to_mask(h):
    return sum(1 << i for i in h)


def time_pyds(m1, m2, min_time):
    """Mean seconds per combination: repeat until min_time has passed (at least once)."""
    reps, start = 0, time.perf_counter()
    while True:
        result = m1.combine_conjunctive(m2)
        reps += 1
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            return result, elapsed / reps, reps


def run_rust(cases, args):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump({"cases": cases}, f)
        path = f.name
    try:
        if args.rust_bin:
            cmd = [args.rust_bin, path]
        else:
            cmd = ["cargo", "run", "--release", "--quiet", "-p", "cornerbot-mapper",
                   "--example", "ds_combine", "--", path]
        out = subprocess.run(cmd, cwd=REPO, check=True, capture_output=True, text=True)
    except FileNotFoundError:
        hint = ("build it with `cargo build --release -p cornerbot-mapper --example ds_combine`"
                if args.rust_bin else "install a Rust toolchain, or pass --rust-bin")
        die(f"{cmd[0]}: not found; {hint}")
    except subprocess.CalledProcessError as e:
        die(f"{' '.join(cmd)} failed:\n{e.stderr}")
    finally:
        os.unlink(path)
    return {r["name"]: r for r in json.loads(out.stdout)["results"]}


def parse_frames(text):
    """`6-12` or `6,8,10`, each within 1..MAX_FRAME (an argparse type)."""
    try:
        if "-" in text:
            lo, hi = text.split("-")
            frames = list(range(int(lo), int(hi) + 1))
        else:
            frames = [int(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: want a range LO-HI or a list N,N,...")
    if not frames:
        raise argparse.ArgumentTypeError(f"{text!r}: empty range")
    bad = [n for n in frames if not 1 <= n <= MAX_FRAME]
    if bad:
        raise argparse.ArgumentTypeError(f"{text!r}: |Θ| must be within 1..{MAX_FRAME}, got {bad[0]}")
    return frames


def parse_kinds(text):
    kinds = [k for k in text.split(",") if k]
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown kind {unknown[0]!r} (known: {', '.join(KINDS)})")
    if not kinds:
        raise argparse.ArgumentTypeError("no kind given (known: dense, sparse)")
    return kinds


def at_least(lo, convert):
    def parse(text):
        try:
            x = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number")
        if x < lo:
            raise argparse.ArgumentTypeError(f"must be at least {lo}, got {text}")
        return x
    return parse


def main():
    global MassFunction
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                epilog=__doc__.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--frames", default=parse_frames("6-12"), type=parse_frames,
                   help=f"|Θ| values, e.g. 6-12 or 6,8,10 (1..{MAX_FRAME}; default 6-12)")
    p.add_argument("--kinds", default=list(KINDS), type=parse_kinds,
                   help="dense and/or sparse, comma separated (default both)")
    p.add_argument("--sparse-focal", type=at_least(1, int), default=16,
                   help="focal elements of sparse inputs (default 16)")
    p.add_argument("--seed", type=int, default=2005, help="seed of the random inputs (default 2005)")
    p.add_argument("--pyds-min-time", type=at_least(0, float), default=1.0,
                   help="seconds of pyds per case (default 1)")
    p.add_argument("--rust-min-time", type=at_least(0, float), default=0.5,
                   help="seconds of Rust per case (default 0.5)")
    p.add_argument("--conflict-check-max", type=int, default=10,
                   help="check K against pyds (one more pyds combination) up to this |Θ| (default 10)")
    p.add_argument("--rust-bin", help="prebuilt ds_combine binary (default: cargo run --release)")
    args = p.parse_args()
    try:
        from pyds import MassFunction
    except ImportError as e:
        die(f"needs pyds: `pip install py-dempster-shafer` (on an externally managed Python, "
            f"in a venv: see tools/pyds-compare/README.md): {e}")

    rng = random.Random(args.seed)
    frames, kinds = args.frames, args.kinds
    cases, inputs = [], {}
    for n in frames:
        for kind in kinds:
            if kind == "dense":
                a, b = random_dense(rng, n), random_dense(rng, n)
            else:
                a, b = random_sparse(rng, n, args.sparse_focal), random_sparse(rng, n, args.sparse_focal)
            name = f"{kind}-{n}"
            inputs[name] = (n, kind, a, b)
            cases.append({"name": name, "a": {"frame": n, "focal": a},
                          "b": {"frame": n, "focal": b}, "min_time_s": args.rust_min_time})

    rust = run_rust(cases, args)

    header = (f"{'|Θ|':>4} {'kind':>6} {'|F1|x|F2|':>11} {'pyds':>12} {'cornerbot':>12} "
              f"{'path':>15} {'ratio':>10} {'max|Δm|':>9} {'|ΔK|':>9}")
    print(header)
    print("-" * len(header))
    ok = True
    summary = []
    for name, (n, kind, a, b) in inputs.items():
        m1, m2 = to_pyds(n, a), to_pyds(n, b)
        py_result, py_s, _ = time_pyds(m1, m2, args.pyds_min_time)
        r = rust[name]
        if r["error"] is not None:
            print(f"{n:>4} {kind:>6}: cornerbot error {r['error']}")
            ok = False
            continue
        # Agreement over every subset either side has.
        mine = {a_: m for a_, m in r["focal"]}
        theirs = {set_to_mask(h): m for h, m in py_result.items() if m != 0.0}
        dm = max(abs(mine.get(s, 0.0) - theirs.get(s, 0.0)) for s in set(mine) | set(theirs))
        dk = float("nan")
        if n <= args.conflict_check_max:
            k_py = m1.combine_conjunctive(m2, normalization=False)[frozenset()]
            dk = abs(k_py - r["conflict"])
        agree = dm < TOL and not (dk >= TOL)
        ok &= agree
        rs_s = r["ns_per_combination"] * 1e-9
        ratio = py_s / rs_s
        summary.append((n, kind, ratio))
        print(f"{n:>4} {kind:>6} {len(a):>5}x{len(b):<5} {py_s * 1e3:>9.3f} ms {rs_s * 1e6:>9.3f} µs "
              f"{r['path']:>15} {ratio:>9.0f}x {dm:>9.1e} {dk:>9.1e}{'' if agree else '  DISAGREE'}")

    for n, kind, ratio in summary:
        if n == 10 and kind == "dense":
            verdict = "met" if ratio >= 1000 else "NOT met"
            print(f"\ntarget >= 1000x at |Θ| = 10 (dense): {ratio:.0f}x, {verdict}")
    print("agreement (max |Δm| < 1e-9, |ΔK| < 1e-9):", "all cases agree" if ok else "DISAGREEMENT")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
