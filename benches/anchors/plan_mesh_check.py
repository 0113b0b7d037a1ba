"""Re-checks solved paths against the reference PR2 meshes (Coal via ../shared/anchors/refmodel.py).

Each path's consecutive waypoints are interpolated so no joint moves more than 0.5 degrees
between checks; every sample must be collision-free (self-collision pruned by the
reference SRDF) and inside the soft limits.
usage: python plan_mesh_check.py PATHS.json   (written by the plan_benchmark example)
"""
import json, math, os, sys
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "../../../shared/anchors"))
import refmodel

paths = json.load(open(sys.argv[1]))
pr2 = refmodel.Pr2()
names = refmodel.GROUPS["right_arm"]
bad = 0; samples = 0
for p in paths:
    obstacles = [refmodel.obstacle(o) for o in p["obstacles"]]
    checker = refmodel.Checker(pr2, obstacles)
    state = dict(p["state"])
    wp = [np.array(q) for q in p["path"]]
    hit = None
    for a, b in zip(wp[:-1], wp[1:]):
        n = max(1, int(math.ceil(np.max(np.abs(b - a)) / math.radians(0.5))))
        for k in range(n + 1):
            q = a + (b - a) * k / n
            vals = dict(state); vals.update(dict(zip(names, q)))
            samples += 1
            if not pr2.within_limits({k2: vals[k2] for k2 in names}) or checker.in_collision(vals):
                hit = (k, checker.pairs(vals)); break
        if hit: break
    if hit:
        bad += 1
        print(f"seed {p['seed']}: collision {hit[1][:4]}")
print(f"reference-mesh re-check: {len(paths)} paths, {samples} samples at 0.5 deg, {bad} in collision")
