#!/usr/bin/env python3
"""Writes the walking biped10 examples: two steps while the right arm carries the payload.

    python3 schemas/examples/generators/biped10_walk.py    # rewrites the two valid examples

The gait (every number is stated in engine/model/presets/ASSUMPTIONS.md, "Walking"):
  * phases: double support until 0.1 s, the left foot until 0.45 s (the right foot steps),
    double support until 0.55 s, the right foot until 0.9 s (the left foot steps), double support
    until 1.0 s;
  * feet flat throughout; the left foot starts at x = 0, the right one 0.03 m behind it; each
    step moves a foot 0.06 m forward (right -0.03 -> 0.03, left 0 -> 0.06), along a minimum-jerk
    profile (no speed or acceleration at lift-off and touch-down) lifted by at most 0.01 m
    (64 u^3 (1 - u)^3 of the step's phase u);
  * the pelvis upright at 0.47 m; it walks at a constant 0.03 m / 0.45 s from over the left ankle
    at 0.275 s to over the right one at 0.725 s, 0.02 m behind that, and leans back against the
    arm's reach by 0.04 (3 t^2 - 2 t^3) m;
  * the legs' joint angles from planar inverse kinematics (0.25 m shank and thigh, knees forward),
    sampled every 10 ms as natural cubic splines (robot.motions).
The arm's tasks are the standing examples' (biped10-line, biped10-circle), moved with the
shoulder, which stands 0.03 m lower and 0.0383 m further back at t = 0: the arm does the same
motion relative to its shoulder, so the two results differ only by the walk.
"""
import json
import math
import os
import re

LINK = 0.25
PELVIS_Z = 0.47
STEP = 0.06
HALF = STEP / 2
LIFT = 0.01
PHASES = [(0.1, "double"), (0.45, "left"), (0.55, "double"), (0.9, "right"), (1.0, "double")]
SPEED = HALF / 0.45  # m/s, from standing over the left ankle at 0.275 s to the right at 0.725 s
BEHIND = 0.02  # m: the pelvis stays this far behind that walk...
LEAN = 0.04  # m: ...and leans back against the arm's reach by this much over the task, on the
# arm's own cubic time law (3 u^2 - 2 u^3): standing, the arm's reach alone moves the robot's ZMP
# 0.06 m forward over the line task, to the toe at its end.
DT = 0.01


def pelvis_x(t):
    return SPEED * (t - 0.275) - BEHIND - LEAN * (3 * t**2 - 2 * t**3)


def min_jerk(u):
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def swing(t, t0, t1, x0, x1):
    """A foot stepping from x0 to x1 between t0 and t1, on the ground outside."""
    if t <= t0:
        return x0, 0.0
    if t >= t1:
        return x1, 0.0
    u = (t - t0) / (t1 - t0)
    return x0 + (x1 - x0) * min_jerk(u), LIFT * 64 * u**3 * (1 - u) ** 3


def leg(ankle, hip):
    """Shank and thigh angles (about -y, from +z towards -x) putting the knee forward."""
    dx, dz = hip[0] - ankle[0], hip[1] - ankle[1]
    d = math.hypot(dx, dz)
    assert d < 2 * LINK, "out of reach"
    beta = math.atan2(-dx, dz)
    gamma = math.acos(d / (2 * LINK))
    return beta - gamma, beta + gamma  # shank, thigh


def joints(t):
    left = swing(t, 0.55, 0.9, 0.0, STEP)
    right = swing(t, 0.1, 0.45, -HALF, HALF)
    hip = (pelvis_x(t), PELVIS_Z)
    shank_l, thigh_l = leg(left, hip)
    shank_r, thigh_r = leg(right, hip)
    # The chain runs l_foot -> l_ankle -> l_knee -> l_hip -> pelvis -> r_hip -> r_knee -> r_ankle
    # -> r_foot; every axis is -y, so orientations add up: feet and pelvis level.
    return {
        "l_ankle": shank_l,
        "l_knee": thigh_l - shank_l,
        "l_hip": -thigh_l,
        "r_hip": thigh_r,
        "r_knee": shank_r - thigh_r,
        "r_ankle": -shank_r,
    }


def motions():
    times = [round(k * DT, 10) for k in range(int(round(1.0 / DT)) + 1)]
    samples = [joints(t) for t in times]
    return {
        name: {"samples": {"t_s": times, "q_rad": [round(s[name], 12) for s in samples]}}
        for name in samples[0]
    }


def shoulder_offset():
    """Where the right shoulder stands at t = 0 against the standing robot's (x, z)."""
    return pelvis_x(0.0), PELVIS_Z - 2 * LINK


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    valid = os.path.join(here, "..", "valid")
    dx, dz = shoulder_offset()
    robot = {
        "preset": "biped10",
        "motions": motions(),
        "support_phases": [{"until_s": until, "stance": stance} for until, stance in PHASES],
    }
    for task in ("line", "circle"):
        with open(os.path.join(valid, f"biped10-{task}.json")) as f:
            job = json.load(f)
        path = job["task"]["path"]
        for key in ("start_m", "end_m", "center_m"):
            if key in path:
                path[key] = [round(path[key][0] + dx, 12), round(path[key][1] + dz, 12)]
        job["name"] = f"biped10 {task} task while walking two steps (right, then left)"
        job["robot"] = robot
        out = os.path.join(valid, f"biped10-{task}-walking.json")
        text = json.dumps(job, indent=2)
        # Arrays of numbers on one line each (the samples would be a line per number).
        text = re.sub(r"\[\s*(-?[0-9][^\[\]{}\"]*?)\s*\]",
                      lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text)
        with open(out, "w") as f:
            f.write(text + "\n")
        print("wrote", os.path.relpath(out))


if __name__ == "__main__":
    main()
