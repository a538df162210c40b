"""What the study scripts of this folder share: where the repository and the `cornerbot` binary
are, number lists and counts as argparse types, and the exit for bad usage (status 2)."""

import argparse
import os
import sys

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def die(prog, msg):
    """Print `prog: msg` on standard error and exit with status 2."""
    print(f"{prog}: {msg}", file=sys.stderr)
    sys.exit(2)


def numbers(text, ok, want, example):
    """Comma separated numbers each passing `ok` (an argparse type's body)."""
    try:
        values = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: want numbers separated by commas, e.g. {example}")
    if not values or any(not ok(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: want {want}, e.g. {example}")
    return values


def positive_int(text):
    """A whole number ≥ 1 (an argparse type)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number")
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {n}")
    return n


def default_binary():
    """The release build of `cornerbot`, where cargo puts it (CARGO_TARGET_DIR if set)."""
    target = os.environ.get("CARGO_TARGET_DIR") or os.path.join(REPO, "target")
    return os.path.join(target, "release", "cornerbot")
