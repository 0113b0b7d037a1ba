"""Outside check of the `ik` contract binary against the reference URDF.

Targets: Pinocchio FK of the *reference* PR2 URDF for uniformly random right-arm values
inside the soft limits (torso 0.2); our `ik` binary solves them (midpoint seed, 5 ms);
every answer is re-checked with Pinocchio FK on the reference URDF and its limits.
usage: python ik_outside_check.py REFERENCE_URDF IK_BINARY [N]
"""
import json, os, subprocess, sys, tempfile
import numpy as np, pinocchio as pin
from scipy.spatial.transform import Rotation as Rot
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "../../../shared/anchors"))
import pr2_limits

urdf, binary = sys.argv[1], sys.argv[2]
n = int(sys.argv[3]) if len(sys.argv) > 3 else 2000
model = pin.buildModelFromUrdf(urdf); data = model.createData()
lim = pr2_limits.chain(urdf, "torso_lift_link", "r_gripper_tool_frame")
names = [l[0] for l in lim]; lo = np.array([l[2] for l in lim]); hi = np.array([l[3] for l in lim])
base = model.getFrameId("torso_lift_link"); tip = model.getFrameId("r_gripper_tool_frame")

def fk(vals):
    q = pin.neutral(model)
    j = model.joints[model.getJointId("torso_lift_joint")]; q[j.idx_q] = 0.2
    for name, v in zip(names, vals):
        j = model.joints[model.getJointId(name)]
        if j.nq == 2: q[j.idx_q], q[j.idx_q + 1] = np.cos(v), np.sin(v)
        else: q[j.idx_q] = v
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[base].inverse() * data.oMf[tip]

rng = np.random.default_rng(7)
targets = []
for _ in range(n):
    T = fk(rng.uniform(lo, hi))
    targets.append({"xyz": T.translation.tolist(), "quat_xyzw": Rot.from_matrix(T.rotation).as_quat().tolist()})
req = {"group": "right_arm", "tip": "r_gripper_tool_frame", "base": "torso_lift_link",
       "state": {"torso_lift_joint": 0.2}, "seed": "midpoint", "timeout_ms": 5, "targets": targets}
with tempfile.TemporaryDirectory() as d:
    rp, op = os.path.join(d, "req.json"), os.path.join(d, "out.json")
    json.dump(req, open(rp, "w"))
    subprocess.run([binary, "--requests", rp, "--out", op], check=True)
    out = json.load(open(op))
assert out["joint_names"] == names, out["joint_names"]
ok = 0; claimed = 0; us = []
for t, r in zip(targets, out["results"]):
    us.append(r["solve_us"])
    claimed += r["ok"]
    if r["q"] is None: continue
    q = np.array(r["q"])
    inside = all((lo[i] - 1e-9 <= q[i] <= hi[i] + 1e-9) or lim[i][1] == "continuous" for i in range(7))
    T = fk(q)
    pe = np.linalg.norm(T.translation - np.array(t["xyz"]))
    Rt = Rot.from_quat(t["quat_xyzw"]).as_matrix()
    re = np.linalg.norm(pin.log3(Rt.T @ T.rotation))
    if inside and pe <= 1e-4 and re <= 1e-3: ok += 1
us = np.array(us)
print(f"pickplace ik binary, checked by Pinocchio on the reference URDF: n={n} solved={ok/n*100:.2f}% "
      f"(binary claims {claimed/n*100:.2f}%) mean={us.mean():.1f}us median={np.median(us):.1f}us p99={np.percentile(us,99):.1f}us")
