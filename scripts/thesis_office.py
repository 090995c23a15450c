#!/usr/bin/python3
"""Writes the thesis_office scene, or one of the variants its calibration tried.

The thesis does not give the room's size or desk count (docs/thesis_office.md): the scene is an
office floor of `rooms` rooms off a corridor along its south wall, each room `room_w` x `room_d`
metres with a door from the corridor, desks in back-to-back blocks of 2 x `block_cols`, and (with
`partitions`) a 1.6 m screen between a room's two blocks that hides one half of the room from
the other. Calibration varied these (on the `none` condition only) and the robot's speed.

    /usr/bin/python3 scripts/thesis_office.py > datasets/scenes/thesis_office.yaml
    /usr/bin/python3 scripts/thesis_office.py --rooms 3 --block-cols 2 > /tmp/variant.yaml
"""

import argparse
import sys


def fmt(v):
    return f"{v:.2f}".rstrip("0").rstrip(".")


def pt(x, y):
    return f"[{fmt(x)}, {fmt(y)}]"


def build(a):
    corridor = a.corridor
    width = a.rooms * a.room_w
    depth = corridor + a.room_d
    lines = []
    out = lines.append
    out("# thesis_office: the default scene of `coseek run` and `coseek experiment`, calibrated so that")
    out("# its `none` condition matches the thesis's magnitudes (Table 5.1: 156.33 s, 126.33 m, 2.95")
    out("# duplicate searches with three apples). Written by scripts/thesis_office.py; the procedure and")
    out("# every variant tried are in docs/thesis_office.md.")
    out("#")
    block = "back-to-back desk pairs" if a.block_cols == 1 else "desk blocks of 2 x 2"
    out(f"# {a.rooms} rooms of {fmt(a.room_w)} m x {fmt(a.room_d)} m north of a {fmt(corridor)} m corridor;")
    out(f"# each room has a door from the corridor, {a.blocks} {block} and (with screens) a 1.6 m")
    out("# screen between neighbouring blocks. Robot and person start at the corridor's east end.")
    out("name: thesis_office")
    desks_total = a.rooms * a.blocks * 2 * a.block_cols
    out(f'description: "Office floor, {fmt(width)} m x {fmt(depth)} m: {a.rooms} rooms off a corridor, '
        f'{desks_total} desks' + (', screens between desk blocks"' if a.partitions else '"'))
    out("")
    out("defaults:")
    out("  desk: {size: [1.2, 0.7], top_height: 0.72, top_thickness: 0.03, leg_width: 0.05}")
    out("  wall: {thickness: 0.15, height: 2.6}")
    out("")
    out("walls:")
    out(f"  - {{from: [0, 0], to: {pt(width, 0)}}}")
    out(f"  - {{from: {pt(width, 0)}, to: {pt(width, depth)}}}")
    out(f"  - {{from: {pt(width, depth)}, to: {pt(0, depth)}}}")
    out(f"  - {{from: {pt(0, depth)}, to: [0, 0]}}")
    # Corridor wall with one door per room (door centred on the room's corridor side).
    x = 0.0
    for r in range(a.rooms):
        x0 = r * a.room_w
        door_c = x0 + a.room_w / 2.0 + a.door_offset
        d0, d1 = door_c - a.door / 2.0, door_c + a.door / 2.0
        out(f"  - {{from: {pt(x, corridor)}, to: {pt(d0, corridor)}}}")
        x = d1
    out(f"  - {{from: {pt(x, corridor)}, to: {pt(width, corridor)}}}")
    # Walls between rooms.
    for r in range(1, a.rooms):
        xr = r * a.room_w
        out(f"  - {{from: {pt(xr, corridor)}, to: {pt(xr, depth)}}}")
    out("")
    out("desks:")
    boxes = []
    chairs = []
    did = 0
    for r in range(a.rooms):
        x0 = r * a.room_w
        cx = x0 + a.room_w / 2.0
        # Blocks along the room's depth, evenly spaced.
        usable0, usable1 = corridor + 1.8, depth - 1.4
        step = (usable1 - usable0) / a.blocks
        for b in range(a.blocks):
            cy = usable0 + step * (b + 0.5)
            cols = ((0, -0.7), (1, 0.7)) if a.block_cols == 2 else ((0, 0.0),)
            for row, dy in ((0, -0.45), (1, 0.45)):
                for col, dx in cols:
                    did += 1
                    out(f"  - {{id: {did}, center: {pt(cx + dx, cy + dy)}}}")
                    if (did % 2) == 1:
                        yaw = -90 if row == 0 else 90
                        chairs.append((cx + dx, cy + dy + (-0.5 if row == 0 else 0.5), -yaw))
            if a.partitions and b + 1 < a.blocks:
                py = cy + step / 2.0
                boxes.append(("screen", "partition", cx - 0.4, py, a.screen_w, 0.06, 1.6))
        # A shelf against the room's north wall.
        boxes.append(("shelf", "shelf", x0 + 1.4, depth - 0.325, 1.8, 0.4, 1.8))
    out("")
    out("boxes:")
    for i, (name, kind, bx, by, sx, sy, h) in enumerate(boxes):
        out(f"  - {{name: {name}_{i + 1}, kind: {kind}, center: {pt(bx, by)}, "
            f"size: [{fmt(sx)}, {fmt(sy)}, {fmt(h)}]}}")
    out("")
    out("chairs:")
    for (cx, cy, yaw) in chairs:
        out(f"  - {{center: {pt(cx, cy)}, yaw_deg: {yaw}}}")
    out("")
    out("targets: {count: 3, radius: 0.04}")
    out("")
    out(f"robot_start: {{x: {fmt(width - 1.6)}, y: {fmt(corridor / 2)}, yaw_deg: 180}}")
    out(f"person_start: {{x: {fmt(width - 0.8)}, y: {fmt(corridor / 2)}, yaw_deg: 180}}")
    return "\n".join(lines) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rooms", type=int, default=4)
    p.add_argument("--room-w", type=float, default=6.0)
    p.add_argument("--room-d", type=float, default=12.0)
    p.add_argument("--blocks", type=int, default=3, help="desk blocks per room")
    p.add_argument("--block-cols", type=int, default=1, choices=(1, 2),
                   help="desks side by side in a block (1: a back-to-back pair)")
    p.add_argument("--corridor", type=float, default=2.0)
    p.add_argument("--door", type=float, default=1.2)
    p.add_argument("--door-offset", type=float, default=0.0)
    p.add_argument("--screen-w", type=float, default=3.6)
    p.add_argument("--no-partitions", dest="partitions", action="store_false")
    a = p.parse_args()
    sys.stdout.write(build(a))


if __name__ == "__main__":
    main()
