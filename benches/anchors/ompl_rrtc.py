"""Anchor: OMPL RRT-Connect (PyPI `ompl`) with Coal mesh collision checks of the reference
PR2 (../shared/anchors/refmodel.py), on the same generated problems as our benchmark.

usage: python ompl_rrtc.py PATHS.json [N]   (PATHS.json from the plan_benchmark example: each
entry carries the obstacles, the robot state, and our path whose ends are the start and goal)
Reports success, median and p95 planning time including OMPL's simplification.
"""
import json, os, sys, time
from ompl import util as ou
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "../../../shared/anchors"))
import refmodel
from ompl import base as ob, geometric as og

ou.setLogLevel(ou.LOG_WARN)
problems = json.load(open(sys.argv[1]))
n = int(sys.argv[2]) if len(sys.argv) > 2 else len(problems)
pr2 = refmodel.Pr2()
names = refmodel.GROUPS["right_arm"]
lims = [pr2.limits[j] for j in names]
times, solve_times, ok = [], [], 0
for p in problems[:n]:
    checker = refmodel.Checker(pr2, [refmodel.obstacle(o) for o in p["obstacles"]])
    base = dict(p["state"])
    space = ob.RealVectorStateSpace(7)
    b = ob.RealVectorBounds(7)
    for i, (_, lo, hi) in enumerate(lims):
        b.setLow(i, lo); b.setHigh(i, hi)
    space.setBounds(b)
    ss = og.SimpleSetup(space)
    def valid(s):
        vals = dict(base); vals.update({names[i]: s[i] for i in range(7)})
        return not checker.in_collision(vals)
    ss.setStateValidityChecker(valid)
    start, goal = space.allocState(), space.allocState()
    for i in range(7):
        start[i] = p["path"][0][i]; goal[i] = p["path"][-1][i]
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    t = time.perf_counter()
    solved = ss.solve(1.0)
    solve_times.append((time.perf_counter() - t) * 1e3)
    if solved:
        ss.simplifySolution(0.2)
    dt = (time.perf_counter() - t) * 1e3
    times.append(dt)
    ok += bool(solved) and ss.haveExactSolutionPath()
times = np.array(times); st = np.array(solve_times)
print(f"OMPL RRT-Connect + Coal meshes (Python): {n} problems, solved {100*ok/n:.1f}%, "
      f"planning median {np.median(st):.1f} ms, p95 {np.percentile(st, 95):.1f} ms; "
      f"with simplification median {np.median(times):.1f} ms, p95 {np.percentile(times, 95):.1f} ms")
