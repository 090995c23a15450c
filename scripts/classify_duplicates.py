#!/usr/bin/python3
"""Classifies the robot's duplicate searches of `coseek run` outputs, one by one.

Usage: /usr/bin/python3 scripts/classify_duplicates.py [--scene datasets/scenes/office.yaml]
           [--verbose] RUN_DIR [RUN_DIR ...]

Each RUN_DIR holds the events.jsonl and desks.json of one run. A duplicate is a world
`desk-searched` event with by=robot and duplicate=true; its robot desk is the robot's
`desk-searched` event of the same time whose centre lies on that true desk. Classes:

  a  no information: nothing the robot logged between the person's search of the desk and the
     robot's search says the person searched it (split: a-unseen, the person was out of the
     robot's sight during that search; a-seen, it was in sight but the robot attributed nothing
     to the desk, e.g. the desk was not yet detected);
  b  information that the person searched it (seen searching, an estimation or prediction
     candidate or the selected answer through the desk, a told intention), yet it was searched;
  c  race: the robot had chosen the desk (object exploration, without a break) before the
     person's search of it ended;
  d  incidental: the robot's current action was not object exploration of this desk (driving
     past to a frontier or another desk, approaching the person to ask, talking);
  e  own repeat: only the robot had searched the desk before (two robot desks on one true desk).

d is split by the robot's action and also reported with the information test (d-info when the
robot had information as in b). Prints one line per duplicate with --verbose, and the counts.
"""

import collections
import json
import os
import re
import sys

import yaml


def true_desks(scene_path):
    with open(scene_path) as f:
        scene = yaml.safe_load(f)
    size0 = scene.get("defaults", {}).get("desk", {}).get("size", [1.2, 0.7])
    out = {}
    for d in scene["desks"]:
        sx, sy = d.get("size", size0)
        yaw = abs(d.get("yaw_deg", 0.0)) % 180.0
        if 45.0 < yaw < 135.0:
            sx, sy = sy, sx
        out[d["id"]] = (d["center"][0], d["center"][1], sx / 2.0, sy / 2.0)
    return out


def true_desk_of(desks, p, margin=0.05):
    for i, (cx, cy, hx, hy) in desks.items():
        if abs(p[0] - cx) <= hx + margin and abs(p[1] - cy) <= hy + margin:
            return i
    return None


DESK_RE = re.compile(r"^desk (\d+)$")


def desks_in_stops(stops):
    out = set()
    for s in stops:
        m = DESK_RE.match(s)
        if m:
            out.add(int(m.group(1)))
    return out


def classify_run(run_dir, desks):
    events = []
    with open(os.path.join(run_dir, "events.jsonl")) as f:
        for line in f:
            events.append(json.loads(line))
    final_map = {}
    try:
        with open(os.path.join(run_dir, "desks.json")) as f:
            for d in json.load(f)["desks"]:
                poly = d["polygon"]
                c = (sum(p[0] for p in poly) / len(poly), sum(p[1] for p in poly) / len(poly))
                final_map[d["id"]] = true_desk_of(desks, c)
    except (OSError, KeyError, ValueError):
        pass

    rows = []
    person_searches = collections.defaultdict(list)  # true desk -> [(start, end)]
    search_start = {}
    robot_searched = collections.defaultdict(list)  # true desk -> times
    decisions = []  # (t, action, target)
    robot_desk_at = {}  # robot desk id -> true desk (from its desk-searched centre)
    pending_robot = []  # robot desk-searched events of the current time
    predictions = []  # times of prediction events while the person was in view
    info = collections.defaultdict(list)  # robot desk id -> [(t, kind)]
    condition = ""
    for e in events:
        t, agent, typ = e["t"], e["agent"], e["type"]
        if typ == "run-start":
            condition = e.get("condition", "")
        if agent == "person" and typ == "person-search-start":
            search_start[e["desk"]] = t
        if agent == "robot":
            if typ == "decision":
                decisions.append((t, e.get("action"), e.get("target")))
            elif typ == "desk-searched":
                pending_robot.append(e)
                robot_desk_at[e["desk"]] = true_desk_of(desks, e["centre_m"])
            elif typ == "prediction":
                # A prediction from the last sighting (unseen_s above a camera period) is no
                # sign that the person was in view.
                if e.get("unseen_s", 0.0) <= 0.5 + 1e-6:
                    predictions.append(t)
                if len(e.get("candidates", [])) == 1:
                    for d in desks_in_stops(e["candidates"][0]["stops"]):
                        info[d].append((t, "prediction"))
            elif typ == "person-seen-searching":
                info[e["desk"]].append((t, "seen-searching"))
            elif typ == "person-intention":
                info[e["desk"]].append((t, "intention"))
            elif typ == "estimation":
                cands = e.get("candidates", [])
                for k, c in enumerate(cands):
                    for d in desks_in_stops(c["stops"]):
                        kind = "estimation" if len(cands) == 1 else "estimation-candidate"
                        info[d].append((t, kind))
                for d in e.get("common_desks", []):
                    info[d].append((t, "estimation-common"))
            elif typ == "answer" and "selected_stops" in e:
                for d in desks_in_stops(e["selected_stops"]):
                    info[d].append((t, "answer"))
        if agent == "world" and typ == "desk-searched":
            D = e["desk"]
            if e["by"] == "person":
                person_searches[D].append((search_start.get(D, t), t))
                continue
            # The robot's desk of this world event: the earliest pending one on D.
            rdesk = None
            for k, re_ in enumerate(pending_robot):
                if true_desk_of(desks, re_["centre_m"]) == D:
                    rdesk = re_["desk"]
                    del pending_robot[k]
                    break
            if e["duplicate"]:
                rows.append(classify_one(t, D, rdesk, person_searches, robot_searched, decisions,
                                         info, predictions, final_map, robot_desk_at))
                rows[-1]["run"] = run_dir
                rows[-1]["condition"] = condition
            robot_searched[D].append(t)
    return rows


def classify_one(t, D, rdesk, person_searches, robot_searched, decisions, info, predictions,
                 final_map, robot_desk_at):
    row = {"t": t, "desk": D, "robot_desk": rdesk}
    prior_person = [s for s in person_searches.get(D, []) if s[1] <= t]
    if not prior_person:
        row["cls"] = "e"
        row["detail"] = "only the robot searched it before"
        return row
    p_start, p_end = prior_person[0]
    row["person_search"] = [p_start, p_end]
    # Robot desk ids that stand for D (the searched one, and any whose final outline lies on D).
    ids = {rdesk} if rdesk is not None else set()
    ids |= {i for i, d in final_map.items() if d == D}
    ids |= {i for i, d in robot_desk_at.items() if d == D}
    # Information the robot logged about these ids between the person's search start and t.
    got = sorted({k for i in ids for (ti, k) in info.get(i, []) if p_start - 1e-6 <= ti <= t})
    row["info"] = got
    row["person_in_view"] = any(p_start - 1.0 <= tp <= p_end + 1.0 for tp in predictions)
    before = [d for d in decisions if d[0] < t + 1e-9]
    # Decisions logged at t after the desk-searched event are triggered by it: the last decision
    # strictly before t is the one the robot was carrying out (one at t came first only when not
    # triggered by the search, which the event order cannot tell apart here: take strictly before).
    before = [d for d in decisions if d[0] < t - 1e-9] or before
    cur = before[-1] if before else (0.0, None, None)
    row["action"] = cur[1]
    chosen = cur[1] == "object-exploration" and cur[2] in ids
    if not chosen:
        row["cls"] = "d"
        row["detail"] = "robot was doing %s %s" % (cur[1], cur[2])
        if got:
            row["cls_info"] = "d-info"
        return row
    # Start of the streak of decisions for this desk.
    t0 = cur[0]
    for d in reversed(before):
        if d[1] == "object-exploration" and d[2] in ids:
            t0 = d[0]
        else:
            break
    row["chosen_s"] = t0
    if p_end > t0:
        row["cls"] = "c"
        row["detail"] = "robot chose it at %.1f, person searched %.1f-%.1f" % (t0, p_start, p_end)
        return row
    if got:
        row["cls"] = "b"
        row["detail"] = "info " + ",".join(got)
        return row
    row["cls"] = "a-seen" if row["person_in_view"] else "a-unseen"
    row["detail"] = "no information"
    return row


def main(argv):
    scene = "datasets/scenes/office.yaml"
    verbose = False
    dirs = []
    k = 1
    while k < len(argv):
        if argv[k] == "--scene":
            scene = argv[k + 1]
            k += 2
            continue
        if argv[k] == "--verbose":
            verbose = True
        else:
            dirs.append(argv[k])
        k += 1
    if not dirs:
        print(__doc__, file=sys.stderr)
        return 2
    desks = true_desks(scene)
    counts = collections.defaultdict(collections.Counter)
    for d in dirs:
        if not os.path.exists(os.path.join(d, "events.jsonl")):
            print("%s: no events.jsonl" % d, file=sys.stderr)
            return 2
        for row in classify_run(d, desks):
            c = row["condition"]
            counts[c][row["cls"]] += 1
            counts[c]["total"] += 1
            if row["cls"] == "d":
                counts[c]["d:" + str(row["action"])] += 1
                if row.get("cls_info"):
                    counts[c]["d-info"] += 1
            if verbose:
                print("%s t=%.1f desk %d (robot %s) %s: %s%s" %
                      (os.path.basename(row["run"].rstrip("/")), row["t"], row["desk"],
                       row["robot_desk"], row["cls"], row["detail"],
                       " [info %s]" % ",".join(row["info"]) if row.get("info") else ""))
    for c in sorted(counts):
        print(c, dict(sorted(counts[c].items())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
