#!/usr/bin/env python3
"""Independent check of a physics run's scores: recomputes them from the run's MCAP log and
compares them with its result.json.

    pip install mcap
    python3 tools/score-check/check.py RUN_DIR          # RUN_DIR/run.mcap and RUN_DIR/result.json
    python3 tools/score-check/check.py RUN_DIR -v       # every figure, not only the failures

The log holds what the check needs (crates/runlog/FORMAT.md): the ground truth (`/ground_truth`,
10 Hz with the default view period), the odometry (`/odom`, same samples), the raw frames
(`/cornerbot/frames`: encoder counts), the corner events (`/cornerbot/corners`), the detections
(`/log` lines "… corner detected; manoeuvre starts" of source `behaviors`), the mapper events
(`/cornerbot/mapper`), and the scenario, robot and world files (metadata and attachments). The
definitions are those of README.md, docs/json-outputs.md and docs/sharding.md; where they leave
something open, tools/score-check/README.md says what was taken and from where.

The ground truth is logged only every 5th frame, so the true pose at a detection and the true
travel at an event are interpolated between samples: those figures are compared within stated
tolerances (TOL below), counts and outcomes exactly. Exit status: 0 every figure agrees, 1 some
disagree (each is listed with both values), 2 the inputs could not be read.
"""

import argparse
import bisect
import json
import math
import os
import posixpath
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ron  # noqa: E402  (next to this file)

try:
    from mcap.reader import make_reader
except ImportError as e:  # pragma: no cover - environment problem, not a check failure
    print(f"check.py needs the `mcap` package (pip install mcap): {e}", file=sys.stderr)
    sys.exit(2)

# Tolerances of the compared figures (absolute unless said). Why each is what it is:
TOL = {
    # Exact in the log (the corner events' floats round-trip; the turns are geometry).
    "exact": 1e-9,
    # Times: log times are integer nanoseconds, result.json's seconds are floats.
    "time_s": 1e-6,
    # A pose interpolated between 10 Hz truth samples: the robot moves ≤ 3 cm in 0.1 s, on a
    # line or a 0.2 m arc, so linear interpolation is off by well under a millimetre.
    "pose_m": 2e-3,
    # True travel: the back end sums its travel along the heading at every 100 Hz physics step,
    # we sum the 10 Hz steps projected on their mean heading and interpolate at the ends; the
    # difference is a few millimetres per edge.
    "path_m": 0.01,
    # Relative edge errors built on those travels (edges of 1 m and more: 0.01 m is 1 %, but
    # the errors of the travel sums mostly cancel between the ends of an edge).
    "relative": 2e-3,
    # Run distances (the whole run: chords lose a little on every arc).
    "distance_rel": 2e-3,
    "distance_abs": 0.05,
}

DETECTION_TEXT = "corner detected; manoeuvre starts"


class InputError(Exception):
    """The inputs could not be read (exit 2)."""


# ---------------------------------------------------------------- reading the log


def read_log(path):
    """Everything the check uses from the MCAP file at `path`."""
    topics = {
        "/ground_truth": [],
        "/odom": [],
        "/cornerbot/frames": [],
        "/cornerbot/corners": [],
        "/cornerbot/mapper": [],
        "/cornerbot/mapper_start": [],
        "/log": [],
    }
    metadata, attachments = {}, {}
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            for _schema, channel, message in reader.iter_messages(topics=list(topics)):
                topics[channel.topic].append((message.log_time, json.loads(message.data)))
            for m in reader.iter_metadata():
                metadata[m.name] = dict(m.metadata)
            for a in reader.iter_attachments():
                attachments[a.name] = a.data.decode("utf-8")
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror or e}") from e
    except Exception as e:  # the mcap package raises its own types for damaged files
        raise InputError(f"{path}: not a readable MCAP log: {e}") from e
    for t in ("/ground_truth", "/cornerbot/frames"):
        if not topics[t]:
            raise InputError(f"{path}: no {t} messages (a physics run's log has them; "
                             "was it recorded with the views off, or on the board?)")
    if "cornerbot.run" not in metadata:
        raise InputError(f"{path}: no cornerbot.run metadata record")
    return topics, metadata, attachments


def yaw(q):
    """Heading of a rotation about z given as a quaternion {x, y, z, w}."""
    return 2.0 * math.atan2(q["z"], q["w"])


def unwrap(angles):
    out = []
    for a in angles:
        if out:
            a = out[-1] + math.remainder(a - out[-1], 2 * math.pi)
        out.append(a)
    return out


class Track:
    """Poses sampled in time, with their cumulative path length (travel along the heading: each
    sample step projected on the mean of its two headings, as `Truth::path_length` is defined);
    linear interpolation."""

    def __init__(self, messages):
        self.t = [ns for ns, _ in messages]
        self.x = [m["pose"]["position"]["x"] for _, m in messages]
        self.y = [m["pose"]["position"]["y"] for _, m in messages]
        self.theta = unwrap([yaw(m["pose"]["orientation"]) for _, m in messages])
        self.path = [0.0]
        for i in range(1, len(self.t)):
            h = 0.5 * (self.theta[i] + self.theta[i - 1])
            self.path.append(self.path[-1] + (self.x[i] - self.x[i - 1]) * math.cos(h)
                             + (self.y[i] - self.y[i - 1]) * math.sin(h))

    def index(self, t_ns):
        """Exact sample index at `t_ns`, or None."""
        i = bisect.bisect_left(self.t, t_ns)
        return i if i < len(self.t) and self.t[i] == t_ns else None

    def _at(self, series, t_ns):
        t = self.t
        i = bisect.bisect_left(t, t_ns)
        if i < len(t) and t[i] == t_ns:
            return series[i]
        if i == 0:
            return series[0]
        if i == len(t):
            # Past the last sample (the run's last frames): extrapolate the last step's rate.
            if len(t) < 2:
                return series[-1]
            i = len(t) - 1
        f = (t_ns - t[i - 1]) / (t[i] - t[i - 1])
        return series[i - 1] + f * (series[i] - series[i - 1])

    def pose(self, t_ns):
        return (self._at(self.x, t_ns), self._at(self.y, t_ns), self._at(self.theta, t_ns))

    def path_at(self, t_ns):
        return self._at(self.path, t_ns)


# ---------------------------------------------------------------- the world and its circuit


def field(node, key, default=None):
    if isinstance(node, ron.Node):
        return ron.unwrap_some(node.get(key, default))
    return default


def point(p):
    if isinstance(p, ron.Node):
        return (float(p.items[0]), float(p.items[1]))
    return (float(p[0]), float(p[1]))


def signed_area(poly):
    return 0.5 * sum(poly[i][0] * poly[(i + 1) % len(poly)][1]
                     - poly[(i + 1) % len(poly)][0] * poly[i][1] for i in range(len(poly)))


def circuit(world, spec):
    """The true corners a follower meets around one wall loop (crates/world/FORMAT.md,
    "Corner types and directions"): [(kind, (x, y), turn)], corner 0 the start vertex."""
    wall = field(spec, "wall", ron.Node("Boundary"))
    start = int(field(spec, "corner", 0))
    side = field(spec, "side", ron.Node("Right")).name
    if wall.name == "Boundary":
        poly, island = field(world, "boundary"), False
    else:
        poly, island = field(world, "islands")[int(wall.items[0])], True
    poly = [point(p) for p in poly]
    if len(poly) > 1 and poly[-1] == poly[0]:
        poly = poly[:-1]
    n = len(poly)
    # Wall on the right: counter-clockwise around the boundary, clockwise around an island.
    travel_ccw = (side == "Right") != island
    forward = travel_ccw == (signed_area(poly) > 0)
    order = [(start + j) % n if forward else (start - j) % n for j in range(n)]
    corners = []
    for j in range(n):
        a, b, c = poly[order[j - 1]], poly[order[j]], poly[order[(j + 1) % n]]
        turn = math.remainder(math.atan2(c[1] - b[1], c[0] - b[0])
                              - math.atan2(b[1] - a[1], b[0] - a[0]), 2 * math.pi)
        # Interior: the robot turns away from the wall (left with the wall on its right).
        interior = turn > 0 if side == "Right" else turn < 0
        corners.append(("interior" if interior else "exterior", b, turn))
    return corners, poly


def walls_of(world):
    loops = [field(world, "boundary")] + list(field(world, "islands", []) or [])
    out = []
    for loop in loops:
        pts = [point(p) for p in loop]
        if len(pts) > 1 and pts[-1] == pts[0]:
            pts = pts[:-1]
        out += [(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    return out


def seg_dist(p, q, a, b):
    """Smallest distance between segments pq and ab (0 when they cross)."""
    def cross(o, u, v):
        return (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])

    d1, d2, d3, d4 = cross(a, b, p), cross(a, b, q), cross(p, q, a), cross(p, q, b)
    if ((d1 > 0) != (d2 > 0)) and ((d3 > 0) != (d4 > 0)) and d1 and d2 and d3 and d4:
        return 0.0

    def pt_seg(r, u, v):
        dx, dy = v[0] - u[0], v[1] - u[1]
        L = dx * dx + dy * dy
        s = 0.0 if L == 0 else max(0.0, min(1.0, ((r[0] - u[0]) * dx + (r[1] - u[1]) * dy) / L))
        return math.hypot(r[0] - u[0] - s * dx, r[1] - u[1] - s * dy)

    return min(pt_seg(p, a, b), pt_seg(q, a, b), pt_seg(a, p, q), pt_seg(b, p, q))


def clearance(pose, half_len, half_wid, walls):
    """Distance from the chassis rectangle at `pose` to the nearest wall (0: touching or
    overlapping)."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    box = [(x + c * dx - s * dy, y + s * dx + c * dy)
           for dx, dy in ((half_len, half_wid), (-half_len, half_wid),
                          (-half_len, -half_wid), (half_len, -half_wid))]
    edges = [(box[i], box[(i + 1) % 4]) for i in range(4)]
    return min(seg_dist(p, q, a, b) for a, b in walls for p, q in edges)


# ---------------------------------------------------------------- the inputs of the run


def load_inputs(metadata, attachments, log_path):
    """(scenario node, world node, robot node, run params dict) from the log."""
    run = metadata["cornerbot.run"]
    extra = metadata.get("cornerbot.extra", {})
    try:
        scenario = ron.parse(run["scenario"])
        robot = ron.parse(run["robot"])
    except (KeyError, ron.RonError) as e:
        raise InputError(f"{log_path}: metadata cornerbot.run: scenario or robot: {e}") from e
    params = json.loads(extra.get("physics_run_params", "{}"))
    # The behaviour the run used (side resolved): its detection reach widens the match tolerance.
    params["_behavior"] = json.loads(extra.get("behavior", "{}"))
    source = field(scenario, "world")
    if source is None:
        raise InputError(f"{log_path}: the scenario names no world")
    if source.name == "Inline":
        world = source.items[0]
    else:
        # Attachments are named by their paths; the world's is the scenario file's reference
        # resolved from the scenario's attachment, else (the search goes up the parents) the
        # one attachment that is a world.
        rel = source.items[0]
        wanted = None
        for name in attachments:
            if name.endswith(".ron"):
                try:
                    node = ron.parse(attachments[name])
                except ron.RonError:
                    continue
                if isinstance(node, ron.Node) and node.name in ("Scenario", None) and \
                        field(node, "world") is not None:
                    wanted = posixpath.normpath(posixpath.join(posixpath.dirname(name), rel))
        worlds = {}
        for name, text in attachments.items():
            try:
                node = ron.parse(text)
            except ron.RonError:
                continue
            if isinstance(node, ron.Node) and field(node, "boundary") is not None:
                worlds[name] = node
        if wanted in worlds:
            world = worlds[wanted]
        elif len(worlds) == 1:
            world = next(iter(worlds.values()))
        else:
            raise InputError(f"{log_path}: cannot tell which attachment is the world {rel!r} "
                             f"(attachments: {sorted(attachments)})")
    return scenario, world, robot, params


# ---------------------------------------------------------------- recomputing the scores


def recompute(topics, metadata, attachments, log_path):
    scenario, world, robot, params = load_inputs(metadata, attachments, log_path)
    spec = field(scenario, "circuit") or field(world, "start") or ron.Node(None)
    corners_true, _ = circuit(world, spec)
    n = len(corners_true)
    perimeter = sum(math.hypot(corners_true[i][1][0] - corners_true[i - 1][1][0],
                               corners_true[i][1][1] - corners_true[i - 1][1][1])
                    for i in range(n))
    # testbed::scored_run::match_tolerance: the given tolerance, or the behaviour's detection
    # reach (axle to vertex when an interior corner is detected) plus 0.15 m if that is farther.
    behavior = params["_behavior"]
    reach = math.hypot(float(behavior.get("follow_distance", 0.20)),
                       float(behavior.get("interior_distance", 0.22)))
    tolerance = max(float(params.get("match_tolerance", 0.45)), reach + 0.15)
    start_rule = field(scenario, "start")
    # Automatic start: the robot starts on the wall leaving corner 0, so misses count from it.
    leaves_corner_0 = start_rule is None or start_rule.name == "Auto"
    limits = field(scenario, "limits")
    max_laps = params.get("max_laps")
    if max_laps is None:
        max_laps = field(limits, "max_laps")
    max_time_s = float(field(limits, "max_time_s", 600.0))
    extra_corners = int(params.get("extra_corners", 2))

    truth = Track(topics["/ground_truth"])
    odom = Track(topics["/odom"])
    frames = topics["/cornerbot/frames"]
    frame_index = {ns: i for i, (ns, _) in enumerate(frames)}
    wheels = field(robot, "wheels")
    per_count = 2 * math.pi * float(field(wheels, "radius")) / float(field(wheels, "counts_per_rev"))

    def encoder_travel(i0, i1):
        (l0, r0), (l1, r1) = frames[i0][1]["encoders"], frames[i1][1]["encoders"]
        return ((l1 - l0) + (r1 - r0)) / 2 * per_count

    detections = [ns for ns, m in topics["/log"]
                  if m.get("name") == "behaviors" and DETECTION_TEXT in m.get("message", "")]

    # Match every corner event's detection to the true circuit (docs/json-outputs.md
    # `corners[]`, `detection`; crates/testbed/src/scored_run.rs module docs).
    events = [ns for ns, _ in topics["/cornerbot/corners"]]

    def passes(last, from_ns, to_ns):
        """True corners passed undetected from the match at `last` (its event at `from_ns`, None:
        the start) up to `to_ns` (exclusive; None: the end): the next in order, each once the
        true pose has come within the tolerance and left it again with no detection waiting for
        its event (scored_run.rs module docs). From the /ground_truth samples, which the frames'
        own poses may cross a disc's edge between."""
        passed, inside = 0, False
        lo = 0 if from_ns is None else bisect.bisect_right(truth.t, from_ns)
        hi = len(truth.t) if to_ns is None else bisect.bisect_left(truth.t, to_ns)
        for i in range(lo, hi):
            t = truth.t[i]
            k = bisect.bisect_right(detections, t)
            last_det = detections[k - 1] if k else None
            k = bisect.bisect_right(events, t)
            last_ev = events[k - 1] if k else None
            pending = last_det is not None and (last_ev is None or last_det > last_ev)
            kind, pos, _turn = corners_true[(last + passed + 1) % n]
            if math.hypot(pos[0] - truth.x[i], pos[1] - truth.y[i]) <= tolerance:
                inside = True
            elif inside and not pending:
                inside = False
                passed += 1
        return passed

    detected = correct = spurious = missed = 0
    last = 0 if leaves_corner_0 else None
    last_match_ns = None
    out_corners = []
    prev_ns, prev_frame = None, 0
    for ns, ev in topics["/cornerbot/corners"]:
        # The detection of this corner: the last one since the previous event.
        ds = [d for d in detections if (prev_ns is None or d >= prev_ns) and d < ns]
        det_ns = ds[-1] if ds else ns
        pose = truth.pose(det_ns)
        detected += 1
        best = None
        for j, (kind, pos, _turn) in enumerate(corners_true):
            if kind != ev["kind"]:
                continue
            d = math.hypot(pos[0] - pose[0], pos[1] - pose[1])
            if d <= tolerance and (best is None or d < best[1]):
                best = (j, d)
        dup, miss = False, 0
        if best is None:
            spurious += 1
        else:
            j = best[0]
            if last is None:
                last = j
            else:
                advance = (j - last) % n
                # Corners passed since the last match lie before this one: whole laps of
                # them make the step longer (scored_run.rs module docs).
                p = passes(last, last_match_ns, ns) if n else 0
                if p > 0 and p + 1 >= advance:
                    advance += n * ((p + 1 - advance) // n)
                # Half the perimeter or more of true path since the last match (the start) is
                # a lap, whatever the passes (scored_run.rs module docs); rounded half up.
                travelled = truth.path_at(ns) - (
                    truth.path_at(last_match_ns) if last_match_ns is not None else 0.0)
                if advance == 0 and perimeter > 0 and travelled >= 0.5 * perimeter:
                    advance = n * max(1, math.floor(travelled / perimeter + 0.5))
                if advance == 0:
                    dup = True
                else:
                    last += advance
                    miss = advance - 1
            if dup:
                spurious += 1
            else:
                correct += 1
                missed += miss
                last_match_ns = ns
        if ns not in frame_index:
            raise InputError(f"{log_path}: corner event at {ns} ns has no frame at that time")
        fi = frame_index[ns]
        out_corners.append({
            "event": ev,
            "detected_at_s": det_ns / 1e9,
            "true_pose": pose,
            "true_corner": best[0] if best else None,
            "match_distance": best[1] if best else None,
            "duplicate": dup,
            "missed_before": miss,
            "travel": encoder_travel(prev_frame, fi),
            "true_path": truth.path_at(ns) - (truth.path_at(prev_ns) if prev_ns is not None else 0.0),
            "log_ns": ns,
        })
        prev_ns, prev_frame = ns, fi

    # Corners passed undetected after the last match (or from the start) are missed too.
    if last is not None and n:
        missed += passes(last, last_match_ns, None)

    precision = 1.0 if detected == 0 else correct / detected
    recall = 1.0 if correct + missed == 0 else correct / (correct + missed)

    # Odometry error per edge (json-outputs.md `edges`).
    rels, max_abs, turn_errs = [], 0.0, []
    for i, c in enumerate(out_corners):
        if c["true_path"] > 0.05:  # see README: edges of no true travel are not scored
            rels.append((c["travel"] - c["true_path"]) / c["true_path"])
            max_abs = max(max_abs, abs(c["travel"] - c["true_path"]))
        if i > 0 and not c["duplicate"] and c["missed_before"] == 0 and \
                out_corners[i - 1]["true_corner"] is not None and c["true_corner"] is not None:
            turn_errs.append(c["event"]["heading_change"] - corners_true[c["true_corner"]][2])
    edges = {
        "edges": len(rels),
        "mean_relative": sum(rels) / len(rels) if rels else 0.0,
        "rms_relative": math.sqrt(sum(r * r for r in rels) / len(rels)) if rels else 0.0,
        "max_abs_m": max_abs,
        "turns": len(turn_errs),
        "turn_rms_deg": math.degrees(math.sqrt(sum(e * e for e in turn_errs) / len(turn_errs)))
        if turn_errs else 0.0,
    }

    # Loop outcome from the mapper's events (json-outputs.md *outcome*).
    events = topics["/cornerbot/mapper"]
    made = [m for _, m in events if m.get("event") == "hypothesis_made"]
    acc = [(ns, m) for ns, m in events if m.get("event") == "accepted"]
    truth_of = {}
    for _, m in events:
        if m.get("event") == "vertex":
            # Vertex k is made from the k-th event after v_0's (index k of the corner events).
            k = m["vertex"]
            truth_of[k] = out_corners[k]["true_corner"] if k < len(out_corners) else None
    if out_corners:
        truth_of[0] = out_corners[0]["true_corner"]
    start_corner = out_corners[0]["true_corner"] if out_corners else None
    correct_made = start_corner is not None and any(
        truth_of.get(h["vertex"]) == start_corner for h in made)
    accepted = None
    if acc:
        ns, a = acc[0]
        accepted = {
            "vertex": a["vertex"],
            "true_corner": truth_of.get(a["vertex"]),
            "belief": a["belief"],
            "at_vertex": a["at_vertex"],
            "time_s": ns / 1e9,
            "distance_m": truth.path_at(ns),
        }
        is_start = start_corner is not None and accepted["true_corner"] == start_corner
        outcome = "correct" if is_start else "incorrect_accepted"
    else:
        outcome = "undecided" if correct_made else "correct_never_made"

    # The run's end: the last frame (one truth sample every 5th frame: extrapolated there).
    end_ns = frames[-1][0]
    laps = 0.0 if last is None else last / max(n, 1)
    if acc:
        after = sum(1 for ns, _ in topics["/cornerbot/corners"] if ns > acc[0][0])
    else:
        after = None
    if max_laps is not None and last is not None and last >= int(max_laps) * n:
        end = "lap_limit"
    elif after is not None and after >= extra_corners:
        end = "closed"
    elif end_ns / 1e9 + 0.5 * frame_period(frames) >= max_time_s:
        end = "time_limit"
    else:
        end = "stopped"

    # Drift: dead-reckoned against true position at the last sample (docs/sharding.md
    # `final_drift_m`), odometry expressed in the world from the true start pose.
    start = truth.pose(truth.t[0])

    def odom_world(i):
        c, s = math.cos(start[2]), math.sin(start[2])
        ox, oy = odom.x[i], odom.y[i]
        return (start[0] + c * ox - s * oy, start[1] + s * ox + c * oy, start[2] + odom.theta[i])

    last_i = len(odom.t) - 1
    ow = odom_world(last_i)
    final_drift = math.hypot(truth.x[last_i] - ow[0], truth.y[last_i] - ow[1]) \
        if odom.t[last_i] == truth.t[last_i] else None

    # Wall contacts: the chassis rectangle against the walls at every truth sample.
    chassis = field(robot, "chassis")
    walls = walls_of(world)
    half_len, half_wid = float(field(chassis, "length")) / 2, float(field(chassis, "width")) / 2
    gaps = [clearance((truth.x[i], truth.y[i], truth.theta[i]), half_len, half_wid, walls)
            for i in range(len(truth.t))]

    # r* from the world (README "The paper's experiment"): half the distance from v_0's true
    # corner to the nearest other corner of its kind, when the scenario does not set it.
    r_star = None
    mapper_section = field(scenario, "mapper")
    sets_r_star = (isinstance(mapper_section, ron.Node) and "r_star" in mapper_section.fields) \
        or params.get("mapper") is not None
    if not sets_r_star and out_corners:
        k0 = start_corner if start_corner is not None else 1 % n
        kind0, p0, _ = corners_true[k0]
        ds = [math.hypot(p[0] - p0[0], p[1] - p0[1])
              for j, (kind, p, _t) in enumerate(corners_true) if kind == kind0 and j != k0]
        if ds:
            r_star = 0.5 * min(ds)

    return {
        "n": n,
        "corners": out_corners,
        "detection": {"detected": detected, "correct": correct, "spurious": spurious,
                      "missed": missed, "precision": precision, "recall": recall},
        "edges": edges,
        "start_corner": start_corner,
        "hypotheses_made": len(made),
        "correct_made": correct_made,
        "accepted": accepted,
        "outcome": outcome,
        "end": end,
        "laps": laps,
        "corners_per_lap": n,
        "frames": len(frames),
        "end_ns": end_ns,
        "distance_m": truth.path_at(end_ns),
        "final_drift_m": final_drift,
        "final_drift_t": odom.t[last_i],
        "min_clearance_m": min(gaps),
        "touch_samples": sum(1 for g in gaps if g <= 1e-3),
        "r_star": r_star,
        "truth": truth,
        "odom_world": odom_world,
        "odom": odom,
        "noise": metadata.get("cornerbot.extra", {}).get("noise"),
        "seed": int(metadata["cornerbot.run"].get("seed", "0")),
        "scenario_name": metadata["cornerbot.run"].get("scenario_name"),
        "corner_truth": metadata.get("cornerbot.corner_truth"),
    }


def frame_period(frames):
    return (frames[1][0] - frames[0][0]) / 1e9 if len(frames) > 1 else 0.02


# ---------------------------------------------------------------- comparing


class Report:
    def __init__(self, verbose):
        self.fails, self.verbose = 0, verbose
        # Per-corner figures are summed up per field in verbose mode: (count, worst |Δ|).
        self.groups = {}

    def check(self, name, got, want, tol=None, rel=None):
        """`got` (recomputed) against `want` (result.json)."""
        if tol is None and rel is None:
            ok = got == want
        elif got is None or want is None:
            ok = got is None and want is None
        else:
            lim = (tol or 0.0) + (rel or 0.0) * abs(want)
            ok = abs(got - want) <= lim
        if not ok:
            self.fails += 1
        group = None
        if name.startswith("corners["):
            group = "corners[*]." + name.split("].", 1)[1]
            count, worst = self.groups.get(group, (0, 0.0))
            if isinstance(got, float) and isinstance(want, (int, float)):
                worst = max(worst, abs(got - want))
            self.groups[group] = (count + 1, worst)
        if not ok or (self.verbose and group is None):
            bound = "" if tol is None and rel is None else \
                f"  (tolerance {tol or 0:g}{f' + {rel:g}×' if rel else ''})"
            print(f"{'ok  ' if ok else 'FAIL'} {name}: recomputed {fmt(got)}, "
                  f"result.json {fmt(want)}{bound}")
        return ok

    def print_groups(self):
        for group, (count, worst) in self.groups.items():
            print(f"     {group}: {count} compared, largest |recomputed − result.json| "
                  f"{worst:.3g}")


def fmt(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    return json.dumps(v) if isinstance(v, (dict, list, type(None), bool)) else str(v)


def compare(mine, res, rep):
    """Every score of result.json against the recomputed one."""
    rep.check("scenario", mine["scenario_name"], res["scenario"])
    rep.check("seed", mine["seed"], res["seed"])
    if mine["noise"] is not None:
        rep.check("noise", mine["noise"], res["noise"])
    rep.check("corners_per_lap", mine["corners_per_lap"], res["corners_per_lap"])
    rep.check("frames", mine["frames"], res["frames"])
    rep.check("time_s", mine["end_ns"] / 1e9, res["time_s"], TOL["time_s"])
    rep.check("distance_m", mine["distance_m"], res["distance_m"],
              TOL["distance_abs"], TOL["distance_rel"])
    rep.check("corners (count)", len(mine["corners"]), len(res["corners"]))
    # The corner matching the log keeps for re-evaluations (metadata cornerbot.corner_truth),
    # against the one recomputed here.
    record = mine["corner_truth"]
    if record is not None:
        try:
            kept = json.loads(record["true_corners"])
            per_lap = int(record["corners_per_lap"])
        except (KeyError, ValueError) as e:
            raise InputError(f"metadata cornerbot.corner_truth: unreadable: {e}") from e
        rep.check("cornerbot.corner_truth.true_corners", [c["true_corner"] for c in mine["corners"]],
                  kept)
        rep.check("cornerbot.corner_truth.corners_per_lap", mine["corners_per_lap"], per_lap)
        # Written only for a run stopped before its limits.
        rep.check("cornerbot.corner_truth.stopped", mine["end"] == "stopped",
                  record.get("stopped") == "true")
    for i, (m, r) in enumerate(zip(mine["corners"], res["corners"])):
        p = f"corners[{i}]"
        rep.check(f"{p}.event", m["event"], r["event"])
        rep.check(f"{p}.vertex", i, r["vertex"])
        rep.check(f"{p}.detected_at_s", m["detected_at_s"], r["detected_at_s"], TOL["time_s"])
        for k, v in zip("xy", m["true_pose"][:2]):
            rep.check(f"{p}.true_pose.{k}", v, r["true_pose"][k], TOL["pose_m"])
        rep.check(f"{p}.true_corner", m["true_corner"], r["true_corner"])
        if m["match_distance"] is not None and r["match_distance"] is not None:
            rep.check(f"{p}.match_distance", m["match_distance"], r["match_distance"],
                      TOL["pose_m"])
        else:
            rep.check(f"{p}.match_distance", m["match_distance"], r["match_distance"])
        rep.check(f"{p}.duplicate", m["duplicate"], r["duplicate"])
        rep.check(f"{p}.missed_before", m["missed_before"], r["missed_before"])
        rep.check(f"{p}.travel", m["travel"], r["travel"], TOL["exact"], 1e-12)
        rep.check(f"{p}.true_path", m["true_path"], r["true_path"], TOL["path_m"])
    for k, v in mine["detection"].items():
        if isinstance(v, float):
            rep.check(f"detection.{k}", v, res["detection"][k], TOL["exact"])
        else:
            rep.check(f"detection.{k}", v, res["detection"][k])
    e, re_ = mine["edges"], res["edges"]
    if rep.verbose:
        rep.print_groups()
    # Where the true travels disagree, say by kind of corner: an in-place turn (interior) that
    # adds travel points at slip jitter counted as distance (README.md, "Known disagreement").
    extra = {"interior": [], "exterior": []}
    for m, r in zip(mine["corners"], res["corners"]):
        extra[m["event"]["kind"]].append(r["true_path"] - m["true_path"])
    parts = [f"{k} {sum(xs) / len(xs) * 100:+.2f} cm ({len(xs)} edges)"
             for k, xs in extra.items() if xs]
    travel_note = (f"note result.json's true travel minus the log's, mean per edge by the kind "
                   f"of corner ending it: {', '.join(parts)}")
    fails_before = rep.fails
    rep.check("edges.edges", e["edges"], re_["edges"])
    rep.check("edges.mean_relative", e["mean_relative"], re_["mean_relative"], TOL["relative"])
    rep.check("edges.rms_relative", e["rms_relative"], re_["rms_relative"], TOL["relative"])
    rep.check("edges.max_abs_m", e["max_abs_m"], re_["max_abs_m"], TOL["path_m"])
    rep.check("edges.turns", e["turns"], re_["turns"])
    rep.check("edges.turn_rms_deg", e["turn_rms_deg"], re_["turn_rms_deg"], 1e-6)
    if rep.verbose or rep.fails > fails_before or any(
            abs(x) > TOL["path_m"] for xs in extra.values() for x in xs):
        print(travel_note)
    rep.check("start_corner", mine["start_corner"], res["start_corner"])
    rep.check("hypotheses_made", mine["hypotheses_made"], res["hypotheses_made"])
    rep.check("correct_made", mine["correct_made"], res["correct_made"])
    rep.check("outcome", mine["outcome"], res["outcome"])
    rep.check("end", mine["end"], res["end"])
    rep.check("laps", mine["laps"], res["laps"], TOL["exact"])
    a, ra = mine["accepted"], res["accepted"]
    rep.check("accepted (present)", a is not None, ra is not None)
    if a and ra:
        for k in ("vertex", "true_corner", "at_vertex"):
            rep.check(f"accepted.{k}", a[k], ra[k])
        rep.check("accepted.belief", a["belief"], ra["belief"], TOL["exact"])
        rep.check("accepted.time_s", a["time_s"], ra["time_s"], TOL["time_s"])
        rep.check("accepted.distance_m", a["distance_m"], ra["distance_m"],
                  TOL["distance_abs"], TOL["distance_rel"])
    if mine["r_star"] is not None:
        rep.check("r_star", mine["r_star"], res["r_star"], 1e-9)

    # The trajectory of result.json against the log's truth and odometry at the same times.
    truth, odom = mine["truth"], mine["odom"]
    traj = res["trajectory"]
    checked = 0
    worst_truth = worst_odom = 0.0
    for p in traj:
        ns = round(p["t"] * 1e9)
        i, j = truth.index(ns), odom.index(ns)
        if i is None or j is None:
            continue
        checked += 1
        worst_truth = max(worst_truth, math.hypot(truth.x[i] - p["truth"]["x"],
                                                  truth.y[i] - p["truth"]["y"]))
        ow = mine["odom_world"](j)
        worst_odom = max(worst_odom, math.hypot(ow[0] - p["odometry"]["x"],
                                                ow[1] - p["odometry"]["y"]))
    rep.check("trajectory samples found in the log", checked > 0 or not traj, True)
    rep.check("trajectory truth vs /ground_truth (worst, m)", worst_truth, 0.0, 1e-9)
    rep.check("trajectory odometry vs start∘/odom (worst, m)", worst_odom, 0.0, 1e-6)
    if traj:
        last = traj[-1]
        drift = math.hypot(last["truth"]["x"] - last["odometry"]["x"],
                           last["truth"]["y"] - last["odometry"]["y"])
        if mine["final_drift_m"] is not None and \
                abs(mine["final_drift_t"] - round(last["t"] * 1e9)) == 0:
            rep.check("final drift (m, last trajectory sample)", mine["final_drift_m"], drift,
                      1e-6)
        elif rep.verbose:
            print(f"note final drift: last trajectory sample at {last['t']} s is not the "
                  f"log's last view sample ({mine['final_drift_t'] / 1e9} s); "
                  f"result.json {drift:.6g} m, log {fmt(mine['final_drift_m'])} m")

    # Wall contacts: what the sampled truth can tell (the back end checks every physics step).
    gap = mine["min_clearance_m"]
    if res["wall_contacts"] == 0:
        rep.check("no wall contact: least sampled chassis clearance > 0.5 mm",
                  gap > 5e-4, True)
    else:
        rep.check("wall contacts: least sampled chassis clearance < 3 cm", gap < 0.03, True)
    rep.check("contact_time_s within the run", 0 <= res["contact_time_s"] <= res["time_s"], True)
    if rep.verbose:
        print(f"note least chassis clearance over {len(truth.t)} truth samples: {gap:.4f} m; "
              f"samples within 1 mm of a wall: {mine['touch_samples']}; "
              f"result.json wall_contacts {res['wall_contacts']}, "
              f"contact_time_s {res['contact_time_s']}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", help="a `cornerbot run` output folder (run.mcap, result.json)")
    ap.add_argument("--log", help="the log, if not RUN_DIR/run.mcap")
    ap.add_argument("--result", help="the result, if not RUN_DIR/result.json")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every figure")
    args = ap.parse_args(argv)
    log = args.log or os.path.join(args.run_dir, "run.mcap")
    result = args.result or os.path.join(args.run_dir, "result.json")
    try:
        try:
            with open(result, encoding="utf-8") as f:
                res = json.load(f)
        except OSError as e:
            raise InputError(f"{result}: cannot read: {e.strerror}") from e
        except ValueError as e:
            raise InputError(f"{result}: not JSON: {e}") from e
        topics, metadata, attachments = read_log(log)
        mine = recompute(topics, metadata, attachments, log)
    except InputError as e:
        print(f"score-check: {e}", file=sys.stderr)
        return 2
    rep = Report(args.verbose)
    try:
        compare(mine, res, rep)
    except (KeyError, TypeError) as e:
        print(f"score-check: {result}: not a cornerbot run result (field {e})", file=sys.stderr)
        return 2
    d = mine["detection"]
    summary = (f"log of {mine['scenario_name']} seed {mine['seed']} ({mine['noise']}): "
               f"outcome {mine['outcome']}, "
               f"{d['detected']} corners ({d['correct']} correct, {d['spurious']} spurious, "
               f"{d['missed']} missed), edge RMS {mine['edges']['rms_relative']:.4f}, "
               f"turn RMS {mine['edges']['turn_rms_deg']:.3f}°")
    if rep.fails:
        print(f"score-check: {log}: {rep.fails} figure(s) of {result} disagree with the log "
              f"({summary})")
        return 1
    print(f"score-check: {result} agrees with {log} ({summary})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
