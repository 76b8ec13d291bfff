"""Reference dynamics of URDF arms from Pinocchio, for tests/urdf.rs.

Usage: python pinocchio_dynamics.py OUT_DIR. For the UR5 (base_link to wrist_3_link) and the
Franka Panda (panda_link0 to the flange panda_link8) shipped by example-robot-data it writes
OUT_DIR/NAME-chain.urdf, the URDF cut down to the links on the path between base and tip
(sfc-tune keeps only those), and prints JSON: per robot the original URDF's path, base, tip,
and at seeded random states q, q', q'' Pinocchio's M (CRBA), g, C q' (nonLinearEffects - g)
and the inverse dynamics (RNEA) plus the URDF's damping times q'.
"""

import json
import pathlib
import site
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin


def robots_dir():
    for s in site.getsitepackages():
        p = pathlib.Path(s) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if p.is_dir():
            return p
    raise SystemExit("example-robot-data's robots folder not found")


def cut(urdf_text, base, tip):
    """The URDF with only the links on the path base..tip and the joints between them."""
    root = ET.fromstring(urdf_text)
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    keep_links, keep_joints, at = {tip}, set(), tip
    while at != base:
        j = joints[at]
        keep_joints.add(j.get("name"))
        at = j.find("parent").get("link")
        keep_links.add(at)
    for e in list(root):
        if e.tag == "link" and e.get("name") not in keep_links:
            root.remove(e)
        elif e.tag == "joint" and e.get("name") not in keep_joints:
            root.remove(e)
        elif e.tag not in ("link", "joint"):
            root.remove(e)
    return ET.tostring(root, encoding="unicode")


def main():
    out = pathlib.Path(sys.argv[1])
    rd = robots_dir()
    arms = [
        ("ur5", rd / "ur_description" / "urdf" / "ur5_robot.urdf", "base_link", "wrist_3_link"),
        ("panda", rd / "panda_description" / "urdf" / "panda.urdf", "panda_link0", "panda_link8"),
    ]
    rng = np.random.default_rng(2024)
    result = {"pinocchio": pin.__version__, "robots": []}
    for name, path, base, tip in arms:
        text = cut(path.read_text(), base, tip)
        chain_file = out / f"{name}-chain.urdf"
        chain_file.write_text(text)
        model = pin.buildModelFromXML(text)
        data = model.createData()
        damping = np.array(model.damping)
        states = []
        for _ in range(12):
            q = rng.uniform(-1.5, 1.5, model.nq)
            qd = rng.uniform(-2.0, 2.0, model.nv)
            qdd = rng.uniform(-4.0, 4.0, model.nv)
            m = pin.crba(model, data, q)
            m = np.triu(m) + np.triu(m, 1).T
            g = pin.computeGeneralizedGravity(model, data, q).copy()
            c = pin.nonLinearEffects(model, data, q, qd).copy() - g
            tau = pin.rnea(model, data, q, qd, qdd).copy() + damping * qd
            states.append(
                {
                    "q": q.tolist(),
                    "qd": qd.tolist(),
                    "qdd": qdd.tolist(),
                    "M": m.tolist(),
                    "g": g.tolist(),
                    "c": c.tolist(),
                    "tau": tau.tolist(),
                }
            )
        result["robots"].append(
            {"name": name, "urdf": str(path), "base": base, "tip": tip, "joints": model.nq, "states": states}
        )
    json.dump(result, sys.stdout)


if __name__ == "__main__":
    main()
