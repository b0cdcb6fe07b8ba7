#!/usr/bin/env python3
"""robodyn against Pinocchio: states, runs, value checks and the timing table.

Called by run.sh (which sets up the virtual environment and compiles driver.cpp); see README.md
next to this file. Steps:

1. Load each URDF with the wheel's bindings (a chain: buildModelFromUrdf, buildReducedModel for
   the locked joints; a tree: buildModelFromUrdf of the whole URDF, nothing locked or reduced; a
   floating base: the whole URDF on a JointModelFreeFlyer root joint) and save it as a Pinocchio
   text archive WORK/states/<robot>.model.txt for the driver. Refuse (exit before any timing)
   unless Pinocchio's joints, turned into identifiers as `robodyn import` does, are the model
   file's coordinates in order, with the same parents, every movable URDF joint (a <mimic> one
   too) is one independent coordinate, and the compared frame hangs on the same joint on both
   sides. Write 64 random states per robot (joints uniform in the URDF position limits clipped
   to [-pi, pi], a floating base's position in [-1, 1]^3 and a random unit quaternion; v in
   [-2, 2], a in [-3, 3]; fixed seeds) to WORK/states/<robot>.txt.
2. Build the Rust bench `compare` of the tests crate twice: with `-C target-cpu=native` (own
   target dir, the like-for-like build against g++ -march=native) and with the default target
   (the repository's target dir). With a random chain among the robots, both builds generate
   the random chains too (ROBODYN_BENCH_RANDOM_CHAINS=1); the native bench then writes their
   URDF, model file and module into WORK/random/, and step 1 runs on them.
3. For each round: run the C++ driver for each robot, then both Rust builds, all on the same
   states files; each writes a JSON file with its timings and the values at every state.
4. Check the values (relative Frobenius error per state, max over states, against 1e-9):
   M, tau, g, the frame's J and classical J̇v, aba, dtau/dq and dqdd/dq between the two sides,
   for a floating base also A_g and C; robodyn's Y a and Pinocchio's Y_std pi against
   Pinocchio's rnea tau (robodyn's regressor is minimal, so Y itself is not compared entry-wise).
5. Time the release build of the generated Panda module alone in a scratch crate under WORK
   (and of the largest random chain's, when random chains run).
6. Print one table: min ns/call over all samples of all rounds, the median of the per-round
   medians, and the ratio Pinocchio / robodyn (of the minima).

Exit status 1 when a value check fails (the table is printed all the same).
"""

import argparse
import importlib.metadata
import importlib.util
import json
import math
import tomllib
import xml.etree.ElementTree as ET
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import time

import numpy as np
import pinocchio as pin

N_STATES = 64
TOL = 1e-9

# Chains as in tests/fixtures/urdf/README.md and models/<robot>.toml: keyed by base and tip; the
# tip link is Pinocchio's body frame compared with robodyn's `tool` frame. Trees (no tip): the
# whole URDF below the base; `frame` is the Pinocchio body frame (a URDF link) compared with the
# robodyn frame of the same name turned into an identifier. Floating bases (`floating`): a tree
# whose base link moves freely (Pinocchio's free flyer, robodyn import --floating). `model` is
# the model file the generated code comes from (coordinates, parents and the frame are checked
# against it).
ROBOTS = [
    dict(
        key="panda",
        model="models/panda.toml",
        urdf="tests/fixtures/urdf/panda.urdf",
        base="panda_link0",
        tip="panda_hand",
        locks={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
        seed=2001,
    ),
    dict(
        key="ur5",
        model="models/ur5.toml",
        urdf="tests/fixtures/urdf/ur5.urdf",
        base="base_link",
        tip="tool0",
        locks={},
        seed=2002,
    ),
    # Generic geometry: the official URDF writes pi/2 as 1.5708, so nothing folds exactly.
    dict(
        key="xarm7",
        model="models/xarm7.toml",
        urdf="tests/fixtures/urdf/xarm7.urdf",
        base="link_base",
        tip="link7",
        locks={},
        seed=2003,
    ),
    # KUKA LBR iiwa 14 from PyPI's pybullet (pybullet_data/kuka_iiwa/model.urdf), the arm of
    # the published CppADCodeGen timings of Pinocchio (1.4 us for the inverse-dynamics gradient,
    # 2.5 us for the forward-dynamics gradient, 3.8 GHz); tests/models/iiwa.toml was imported
    # from it.
    dict(
        key="iiwa",
        model="tests/models/iiwa.toml",
        urdf="pybullet_data:kuka_iiwa/model.urdf",
        base="lbr_iiwa_link_0",
        tip="lbr_iiwa_link_7",
        locks={},
        seed=2004,
    ),
    # Trees, imported by `robodyn import URDF` without --tip (depth first, child joints by name:
    # Pinocchio's joint order). The Allegro hand (right): 16 revolute joints, fixed palm.
    dict(
        key="allegro_hand",
        model="models/allegro_hand.toml",
        urdf="tests/fixtures/urdf/allegro_hand.urdf",
        base="palm_link",
        frame="link_3.0_tip",
        locks={},
        seed=2005,
    ),
    # panda.urdf whole: 7 revolute joints and both prismatic finger joints free. The URDF's
    # <mimic> on panda_finger_joint2 is not applied (buildModelFromUrdf's mimic=False, its
    # default), so finger 2 is an independent coordinate, as in robodyn.
    dict(
        key="panda_fingers",
        model="tests/models/panda_fingers.toml",
        urdf="tests/fixtures/urdf/panda_fingers.urdf",
        base="panda_link0",
        frame="panda_leftfinger",
        locks={},
        seed=2006,
    ),
    # Floating bases, imported by `robodyn import URDF --floating` (the root link and the links
    # fixed to it are the base body; Pinocchio: buildModelFromUrdf on a JointModelFreeFlyer
    # root joint). Solo-12 (tests/fixtures/urdf/solo12.urdf, from example-robot-data): a
    # quadruped, four legs of three revolute joints; the front left foot.
    dict(
        key="solo12",
        model="models/solo12.toml",
        urdf="tests/fixtures/urdf/solo12.urdf",
        base="base_link",
        frame="FL_FOOT",
        floating=True,
        locks={},
        seed=2007,
    ),
    # TALOS (talos_reduced.urdf of the PyPI package example-robot-data, not in the repository:
    # CC BY-NC-ND): a humanoid of 32 revolute joints (legs 2 x 6, torso 2, arms 2 x 7, grippers
    # 2 x 1, head 2; the grippers' <mimic> tags sit on fixed joints); the left sole.
    dict(
        key="talos_reduced",
        model="models/talos_reduced.toml",
        urdf="example-robot-data:talos_data/robots/talos_reduced.urdf",
        base="base_link",
        frame="left_sole_link",
        floating=True,
        locks={},
        seed=2008,
    ),
    # Generic geometry at its worst: seeded random chains of 6, 12 and 24 revolute joints about
    # random axes, at random origins, with random inertias (tests/src/random_chain.rs; no angle a
    # multiple of pi/2, no zero in any transform). Not in the default set (their modules make a
    # long release build): name them with --robots. The URDF and the model file are written by
    # the compare bench itself (ROBODYN_COMPARE_RANDOM_OUT) into WORK/random/ after it is built
    # with ROBODYN_BENCH_RANDOM_CHAINS=1, so Pinocchio gets the chain the bench was generated from.
    dict(key="random_6_1", random=(6, 1), base="base", tip="l6", locks={}, seed=2009),
    dict(key="random_12_1", random=(12, 1), base="base", tip="l12", locks={}, seed=2010),
    dict(key="random_24_1", random=(24, 1), base="base", tip="l24", locks={}, seed=2011),
]

# Words robodyn's URDF import cannot use as identifiers (codegen/src/model/urdf/names.rs).
RESERVED = {
    "as", "async", "await", "base", "break", "const", "continue", "crate", "dyn", "else", "enum",
    "extern", "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod",
    "move", "mut", "pub", "ref", "return", "self", "static", "struct", "super", "trait", "true",
    "type", "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
}


def identifier(name):
    """A URDF name as `robodyn import` turns it into an identifier (names::identifier):
    `joint_0.0` -> `joint_0_0`, `link_3.0_tip` -> `link_3_0_tip`."""
    ident = "".join(c.lower() if c.isascii() and c.isalnum() else "_" for c in name)
    if not ident or set(ident) == {"_"}:
        ident = "j" + ident
    if ident[0].isdigit():
        ident = "j" + ident
    if ident in RESERVED:
        ident += "_joint"
    return ident


def is_tree(robot):
    return "tip" not in robot


def is_floating(robot):
    return robot.get("floating", False)


def first_joint(robot):
    """Index of the first one-dof joint in Pinocchio's model: 1, or 2 after a free flyer."""
    return 2 if is_floating(robot) else 1


def joint_names(robot, model):
    """Pinocchio's one-dof joints in order (a floating base's root joint excluded)."""
    return list(model.names[first_joint(robot):])


def coordinate_name(robot, ids, jid):
    """The model-file name of Pinocchio joint jid (ids: joint_names as identifiers): `base` for
    the universe and a floating base's free flyer."""
    k = jid - first_joint(robot)
    return "base" if k < 0 else ids[k]


def pin_frame(robot):
    """The Pinocchio body frame whose Jacobian and drift are compared."""
    return robot["frame"] if is_tree(robot) else robot["tip"]


def rd_frame(robot):
    """The robodyn frame compared with pin_frame (its `<frame>_jacobian` is timed)."""
    return identifier(robot["frame"]) if is_tree(robot) else "tool"


def rd_drift(robot):
    """robodyn's name of the compared frame's drift (`J̇ v` on a floating base)."""
    return f"{rd_frame(robot)}_jacobian_dot_" + ("v" if is_floating(robot) else "qdot")


def package_dir(package):
    """Where a `package:path` URDF spec's path starts: the directory of an installed Python
    package (pybullet_data), or the robots directory in the cmeel prefix of an installed
    distribution (example-robot-data: cmeel.prefix/share/example-robot-data/robots)."""
    if package.isidentifier():
        found = importlib.util.find_spec(package)
        if found is not None and found.submodule_search_locations:
            return pathlib.Path(list(found.submodule_search_locations)[0])
    try:
        dist = importlib.metadata.distribution(package)
    except importlib.metadata.PackageNotFoundError:
        return None
    path = pathlib.Path(dist.locate_file(f"cmeel.prefix/share/{package}/robots"))
    return path if path.is_dir() else None


def urdf_path(robot, root):
    """The robot's URDF: a path under the repository, or `package:path` inside an installed
    package (pybullet_data, example-robot-data)."""
    spec = robot["urdf"]
    if ":" in spec:
        package, rel = spec.split(":", 1)
        base = package_dir(package)
        if base is None:
            sys.exit(f"{robot['key']}: package {package} not installed (run.sh installs it)")
        return base / rel
    return root / spec


# (Pinocchio timing key, robodyn timing key, label, target ratio). A robot has the rows whose
# keys both sides timed: the derivatives and M^-1 on every base, A_g and C on a floating base.
FUNCTIONS = [
    ("crba", "mass_matrix", "crba / mass_matrix", 4.0),
    ("rnea", "inverse_dynamics", "rnea / inverse_dynamics", 4.0),
    ("gravity", "gravity", "computeGeneralizedGravity / gravity", 4.0),
    # robodyn's timing keys tool_jacobian and tool_jacobian_dot_qdot are the compared frame's
    # functions: tool_* on a chain, e.g. link_3_0_tip_* on a tree, fl_foot_jacobian and
    # fl_foot_jacobian_dot_v on solo12.
    ("jacobian", "tool_jacobian", "computeFrameJacobian / <frame>_jacobian", 3.0),
    ("drift", "tool_jacobian_dot_qdot", "classical drift / <frame>_jacobian_dot_qdot (_dot_v)",
     3.0),
    ("regressor", "regressor", "computeJointTorqueRegressor / regressor", 5.0),
    ("rnea_derivatives", "inverse_dynamics_derivatives",
     "computeRNEADerivatives / inverse_dynamics_derivatives", 3.0),
    ("gravity_derivatives", "gravity_derivative",
     "computeGeneralizedGravityDerivatives / gravity_derivative", 4.0),
    ("minverse", "mass_matrix_inverse", "computeMinverse / mass_matrix_inverse", 3.0),
    ("aba", "forward_dynamics", "aba / forward_dynamics", 3.0),
    ("aba_derivatives", "forward_dynamics_derivatives",
     "computeABADerivatives / forward_dynamics_derivatives", 3.0),
    ("centroidal_map", "centroidal_map", "computeCentroidalMap / centroidal_map", 3.0),
    ("coriolis_matrix", "coriolis_matrix", "computeCoriolisMatrix / coriolis_matrix", 3.0),
]

# Values compared between the two sides (JSON keys of both), per kind of base.
COMMON_VALUES = ["M", "tau", "g", "J", "Jdot_qd", "qdd_forward", "dtau_dq", "dqdd_dq"]
FIXED_VALUES = []
FLOATING_VALUES = ["Ag", "C"]


def reduced_model(urdf, locks):
    full = pin.buildModelFromUrdf(urdf)
    if not locks:
        return full
    q_ref = pin.neutral(full)
    ids = []
    for name, value in locks.items():
        jid = full.getJointId(name)
        if jid >= full.njoints:
            sys.exit(f"lock names unknown joint {name}")
        q_ref[full.joints[jid].idx_q] = value
        ids.append(jid)
    return pin.buildReducedModel(full, sorted(ids), q_ref)


def load_model(robot, root):
    """A chain: the URDF with its locked joints reduced away; a tree: the whole URDF; a floating
    base: the whole URDF on a free flyer (root joint `root_joint`)."""
    urdf = str(urdf_path(robot, root))
    if not is_tree(robot):
        return reduced_model(urdf, robot["locks"])
    if robot["locks"]:
        sys.exit(f"{robot['key']}: a tree is timed whole (no locks)")
    # mimic=False (the default, spelled out): a <mimic> joint is an independent coordinate.
    if is_floating(robot):
        return pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer(), mimic=False)
    return pin.buildModelFromUrdf(urdf, mimic=False)


def refuse(robot, message):
    sys.exit(f"{robot['key']}: {message}; refusing to time")


def check_urdf_joints(robot, root, model):
    """Every movable URDF joint (not locked) is one one-dof coordinate of Pinocchio's model, none
    mimicked; a floating base adds the free flyer as the root joint and nothing else.

    Returns the URDF joints carrying a <mimic> that are coordinates of the model."""
    urdf = ET.parse(urdf_path(robot, root)).getroot()
    movable, mimics = [], []
    for j in urdf.findall("joint"):  # top level (not the <joint> of a <transmission>)
        if j.get("type") == "fixed":
            continue
        if j.get("type") not in ("revolute", "prismatic", "continuous"):
            refuse(robot, f"URDF joint {j.get('name')} of type {j.get('type')}")
        if j.get("name") in robot["locks"]:
            continue
        movable.append(j.get("name"))
        if j.find("mimic") is not None:
            mimics.append(j.get("name"))
    names = joint_names(robot, model)
    if sorted(names) != sorted(movable):
        refuse(robot, f"Pinocchio's joints {names} are not the URDF's movable joints {movable}")
    base_dofs = 6 if is_floating(robot) else 0
    if model.nv != len(movable) + base_dofs:
        refuse(robot, f"Pinocchio's nv = {model.nv} for {len(movable)} movable URDF joints "
               f"and {base_dofs} base velocities (a <mimic> applied?)")
    if getattr(model, "mimicking_joints", None) is not None and len(model.mimicking_joints):
        refuse(robot, f"Pinocchio applied a <mimic> ({list(model.mimicking_joints)})")
    if is_floating(robot) and model.joints[1].shortname() != "JointModelFreeFlyer":
        refuse(robot, f"Pinocchio's root joint is {model.joints[1].shortname()}")
    for j in range(first_joint(robot), model.njoints):
        if model.joints[j].nv != 1 or model.joints[j].nq != 1:
            refuse(robot, f"joint {model.names[j]} of Pinocchio's model has nq = "
                   f"{model.joints[j].nq}, nv = {model.joints[j].nv} (continuous joints would "
                   f"need (cos, sin))")
    return mimics


def check_model_file(robot, root, model):
    """The model file against Pinocchio: kind of base, coordinates (joints in file order),
    parents and the compared frame's joint."""
    spec = tomllib.loads((root / robot["model"]).read_text())
    base_type = spec.get("base", {}).get("type", "fixed")
    if (base_type == "floating") != is_floating(robot):
        refuse(robot, f"{robot['model']} has a {base_type} base")
    joints = spec.get("joints", [])
    file_names = [j["name"] for j in joints]
    names = joint_names(robot, model)
    ids = [identifier(n) for n in names]
    if ids != file_names:
        refuse(robot, f"Pinocchio's joint order {names} (identifiers {ids}) is not the "
               f"coordinate order of {robot['model']} {file_names}")
    if any("motor" in j for j in joints):
        refuse(robot, f"{robot['model']} has motors (extra coordinates)")
    for i, j in enumerate(joints):
        parent = j.get("parent", file_names[i - 1] if i else "base")
        want = coordinate_name(robot, ids, model.parents[i + first_joint(robot)])
        if parent != want:
            refuse(robot, f"joint {names[i]}: parent {want} in Pinocchio, {parent} in "
                   f"{robot['model']}")
    if not model.existFrame(pin_frame(robot), pin.FrameType.BODY):
        refuse(robot, f"no body frame {pin_frame(robot)} in Pinocchio's model")
    fjoint = model.frames[model.getFrameId(pin_frame(robot), pin.FrameType.BODY)].parentJoint
    frames = {f["name"]: f for f in spec.get("frames", [])}
    if rd_frame(robot) not in frames:
        refuse(robot, f"no frame {rd_frame(robot)} in {robot['model']}")
    want = coordinate_name(robot, ids, fjoint)
    if frames[rd_frame(robot)]["parent"] != want:
        refuse(robot, f"frame {rd_frame(robot)} hangs on {frames[rd_frame(robot)]['parent']}, "
               f"Pinocchio's {pin_frame(robot)} on {want}")


def joint_ranges(robot, model):
    """Sampling interval of each one-dof joint: its URDF position limits clipped to [-pi, pi]
    ([-pi, pi] without finite limits)."""
    start = 7 if is_floating(robot) else 0  # q index of the first joint
    lo = np.maximum(model.lowerPositionLimit[start:], -np.pi)
    hi = np.minimum(model.upperPositionLimit[start:], np.pi)
    bad = ~(np.isfinite(lo) & np.isfinite(hi) & (hi > lo))
    lo[bad], hi[bad] = -np.pi, np.pi
    return lo, hi


def sample_state(rng, robot, model, lo, hi):
    """One random (q, v, a): a floating base's position in [-1, 1]^3 and a unit quaternion
    (x, y, z, w) uniform on S^3 (a normalized Gaussian 4-vector), the joints in [lo, hi]; v in
    [-2, 2], a in [-3, 3]."""
    parts = []
    if is_floating(robot):
        parts.append(rng.uniform(-1.0, 1.0, 3))
        quat = rng.normal(size=4)
        parts.append(quat / math.sqrt(math.fsum(quat * quat)))
    parts.append(rng.uniform(lo, hi))
    q = np.concatenate(parts)
    v = rng.uniform(-2.0, 2.0, model.nv)
    a = rng.uniform(-3.0, 3.0, model.nv)
    return q, v, a


def write_states(robot, model, out_dir):
    """WORK/states/<robot>.txt: `robot KEY`, `base fixed|floating`, `joints N NAME...` (the
    one-dof joints; a floating base's root joint is not listed), `states K NQ NV`, then K lines
    of NQ + 2 NV numbers (q, v, a); and the model as a Pinocchio text archive."""
    lo, hi = joint_ranges(robot, model)
    rng = np.random.default_rng(robot["seed"])
    names = joint_names(robot, model)
    lines = [
        f"robot {robot['key']}",
        "base " + ("floating" if is_floating(robot) else "fixed"),
        f"joints {len(names)} " + " ".join(names),
        f"states {N_STATES} {model.nq} {model.nv}",
    ]
    for _ in range(N_STATES):
        q, v, a = sample_state(rng, robot, model, lo, hi)
        lines.append(" ".join(repr(float(x)) for x in np.concatenate([q, v, a])))
    path = out_dir / f"{robot['key']}.txt"
    path.write_text("\n".join(lines) + "\n")
    # The model for the C++ driver, in Pinocchio's own text archive (exact round trip, checked).
    model_path = out_dir / f"{robot['key']}.model.txt"
    model.saveToText(str(model_path))
    reloaded = pin.Model()
    reloaded.loadFromText(str(model_path))
    if not reloaded == model:
        sys.exit(f"{robot['key']}: the model does not survive saveToText/loadFromText")
    return path


def prepare(robots, root, states_dir):
    """Loads and checks every robot's model, then writes its states; returns the models and the
    <mimic> joints per robot."""
    models, mimics = {}, {}
    for robot in robots:
        model = load_model(robot, root)
        mimics[robot["key"]] = check_urdf_joints(robot, root, model)
        check_model_file(robot, root, model)
        write_states(robot, model, states_dir)
        models[robot["key"]] = model
    return models, mimics


def run(cmd, log, env=None, cwd=None):
    """Runs cmd, output to log; exits with the log's tail on failure."""
    with open(log, "w") as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, env=env, cwd=cwd)
    if p.returncode != 0:
        tail = pathlib.Path(log).read_text().splitlines()[-40:]
        sys.exit(f"command failed ({p.returncode}): {' '.join(map(str, cmd))}\n" + "\n".join(tail))


def cargo_bench_executable(root, env, log):
    """Builds the `compare` bench and returns its executable path."""
    cmd = [
        "cargo", "bench", "-p", "robodyn-tests", "--bench", "compare", "--no-run",
        "--message-format=json-render-diagnostics",
    ]
    with open(log, "w") as f:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=f, env=env, cwd=root, text=True)
    if p.returncode != 0:
        tail = pathlib.Path(log).read_text().splitlines()[-40:]
        sys.exit("cargo bench --no-run failed:\n" + "\n".join(tail))
    exe = None
    for line in p.stdout.splitlines():
        try:
            msg = json.loads(line)
        except json.JSONDecodeError:
            continue
        if msg.get("reason") == "compiler-artifact" and msg.get("target", {}).get("name") == "compare":
            exe = msg.get("executable") or exe
    if not exe:
        sys.exit("cargo did not report the compare bench executable")
    return exe


def is_random(robot):
    return "random" in robot


def build_rust(root, work, portable, random):
    """The compare bench built with target-cpu=native (own target dir) and, unless portable is
    false, with the default target: {build name: executable}. With random, both builds generate
    the random chains too (ROBODYN_BENCH_RANDOM_CHAINS=1)."""
    print("building the Rust bench (target-cpu=native, then default target)...", flush=True)
    builds = {}
    base = dict(os.environ)
    if random:
        base["ROBODYN_BENCH_RANDOM_CHAINS"] = "1"
    env = dict(base)
    env["RUSTFLAGS"] = (env.get("RUSTFLAGS", "") + " -C target-cpu=native").strip()
    env["CARGO_TARGET_DIR"] = str(work / "cargo-native")
    builds["native"] = cargo_bench_executable(root, env, work / "cargo-native.log")
    if portable:
        env = dict(base)
        env.pop("RUSTFLAGS", None)
        builds["default"] = cargo_bench_executable(root, env, work / "cargo-default.log")
    return builds


def write_random_chains(robots, exe, work):
    """Has the bench write the random chains' URDF, model file and module into WORK/random/ and
    points each random robot at them; returns their generation times and sizes (by key)."""
    out = work / "random"
    env = dict(os.environ)
    env["ROBODYN_COMPARE_RANDOM_OUT"] = str(out)
    run([exe], work / "random-chains.log", env)
    for robot in robots:
        robot["urdf"] = str(out / f"{robot['key']}.urdf")
        robot["model"] = str(out / f"{robot['key']}.toml")
    return json.loads((out / "random_chains.json").read_text())


def run_driver(args, robot, work, rnd):
    """One round of the C++ driver on one robot: its JSON output."""
    key = robot["key"]
    states_dir = work / "states"
    out = work / "out" / f"pinocchio-{key}-{rnd}.json"
    cmd = [
        str(args.driver), "--model", str(states_dir / f"{key}.model.txt"),
        "--base", robot["base"],
        "--frame", pin_frame(robot), "--states", str(states_dir / f"{key}.txt"),
        "--out", str(out), "--samples", str(args.samples), "--warmup", str(args.warmup),
    ]
    run(cmd, work / f"driver-{key}.log")
    return json.loads(out.read_text())


def run_bench(args, robots, exe, name, root, work, rnd):
    """One round of a Rust build on the robots: its JSON output."""
    out = work / "out" / f"robodyn-{name}-{rnd}.json"
    env = dict(os.environ)
    env.update(
        ROBODYN_COMPARE_STATES=str(work / "states"),
        ROBODYN_COMPARE_ROBOTS=",".join(r["key"] for r in robots),
        ROBODYN_COMPARE_JSON=str(out),
        ROBODYN_COMPARE_SAMPLES=str(args.samples),
        ROBODYN_COMPARE_WARMUP=str(args.warmup),
        ROBODYN_COMPARE_PANDA_RS=str(work / "panda.rs"),
        ROBODYN_COMPARE_GENERATIONS="1" if rnd else "3",
    )
    run([exe], work / f"robodyn-{name}.log", env, root)
    return json.loads(out.read_text())


def run_rounds(args, robots, builds, root, work):
    """Every round: the driver on each robot, then each Rust build. Returns the Pinocchio runs
    per robot and the robodyn runs per build."""
    pin_runs = {r["key"]: [] for r in robots}
    rd_runs = {b: [] for b in builds}
    for rnd in range(args.rounds):
        print(f"round {rnd + 1}/{args.rounds}...", flush=True)
        for robot in robots:
            pin_runs[robot["key"]].append(run_driver(args, robot, work, rnd))
        for name, exe in builds.items():
            rd_runs[name].append(run_bench(args, robots, exe, name, root, work, rnd))
    return pin_runs, rd_runs


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


def check_values(robot, pin_vals, rd_vals):
    """Max relative error over states, per quantity."""
    keys = COMMON_VALUES + (FLOATING_VALUES if is_floating(robot) else FIXED_VALUES)
    worst = {k: 0.0 for k in keys + ["Y a = tau", "Y_std pi = tau"]}
    if len(pin_vals) != len(rd_vals):
        sys.exit("the two sides report different numbers of states")
    for p, r in zip(pin_vals, rd_vals):
        for k in keys:
            worst[k] = max(worst[k], rel_err(r[k], p[k]))
        worst["Y a = tau"] = max(worst["Y a = tau"], rel_err(r["regressor_tau"], p["tau"]))
        worst["Y_std pi = tau"] = max(worst["Y_std pi = tau"], rel_err(p["regressor_tau"], p["tau"]))
    return worst


def value_lines(robots, pin_runs, rd_runs):
    """The value checks of the first round: report lines and whether one failed."""
    kw = max(len(r["key"]) for r in robots)
    failed = False
    lines = [
        "== Values (max over %d states of |a - b|_F / |b|_F, tolerance %.0e) ==" % (N_STATES, TOL)
    ]
    for robot in robots:
        key = robot["key"]
        p_vals = pin_runs[key][0]["values"]
        for name, runs in rd_runs.items():
            worst = check_values(robot, p_vals, runs[0]["robots"][key]["values"])
            bad = [k for k, v in worst.items() if not v <= TOL]
            failed |= bool(bad)
            lines.append(
                f"{key:<{kw}} robodyn[{name}] vs Pinocchio: "
                + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
                + ("  FAILED: " + ", ".join(bad) if bad else "  ok")
            )
    return lines, failed


def combine(timings):
    """Min of the per-round minima and median of the per-round medians."""
    return (
        min(t["min_ns"] for t in timings),
        statistics.median(t["median_ns"] for t in timings),
    )


def timing_lines(args, robots, pin_runs, rd_runs):
    """The timing table: report lines and the targets missed."""
    kw = max(len(r["key"]) for r in robots)
    has_default = "default" in rd_runs
    lw = max(len(f[2]) for f in FUNCTIONS)
    head = (f"{'function (Pinocchio / robodyn)':<{lw}} {'robot':<{kw}} {'Pinocchio':>16} "
            f"{'robodyn':>16} {'ratio':>6} {'target':>7}")
    if has_default:
        head += f" {'robodyn x86-64':>16} {'ratio':>6}"
    lines = [
        "",
        f"== Timing: ns per call, min over {args.rounds} rounds x {args.samples} sweeps of "
        f"{N_STATES} states (median of the per-round medians in parentheses) ==",
        head,
        "-" * len(head),
    ]
    misses = []
    for pkey, rkey, label, target in FUNCTIONS:
        for robot in robots:
            key = robot["key"]
            if pkey not in pin_runs[key][0]["timings"]:
                continue  # not timed for this kind of base
            pmin, pmed = combine([r["timings"][pkey] for r in pin_runs[key]])
            nmin, nmed = combine([r["robots"][key]["timings"][rkey] for r in rd_runs["native"]])
            ratio = pmin / nmin
            met = ratio >= target
            if not met:
                misses.append(f"{label} on {key}: {ratio:.2f}x < {target:.0f}x")
            row = (
                f"{label:<{lw}} {key:<{kw}} {pmin:>7.1f} ({pmed:>6.1f}) {nmin:>7.1f} ({nmed:>6.1f}) "
                f"{ratio:>5.2f}x {'>=' + format(target, '.0f') + 'x':>5}{' ' if met else '!'}"
            )
            if has_default:
                dmin, dmed = combine([r["robots"][key]["timings"][rkey] for r in rd_runs["default"]])
                row += f" {dmin:>7.1f} ({dmed:>6.1f}) {pmin / dmin:>5.2f}x"
            lines.append(row)
    lines.append("('!' marks a ratio below its target; ratio = Pinocchio min / robodyn min)")
    return lines, misses


def model_note(robot, model, pin_run):
    """The note on a robot's coordinates and Pinocchio's regressor."""
    first = first_joint(robot)
    kinds = sorted({model.joints[j].shortname() for j in range(first, model.njoints)})
    regressor = (f"Pinocchio's regressor is {model.nv} x {pin_run['regressor_columns']} "
                 f"(standard parameters")
    if is_floating(robot):
        return (
            f"- {robot['key']}: floating base, nq = {model.nq} (position, quaternion x y z w, "
            f"{model.nv - 6} joints), nv = {model.nv}; joint types {', '.join(kinds)}; "
            f"{regressor}, the base body's 10 first); derivatives in q on the tangent space "
            f"(Pinocchio's convention, both sides)."
        )
    return (
        f"- {robot['key']}: nq = nv = {model.nv}, joint types {', '.join(kinds)}: no continuous "
        f"joint, so Pinocchio's configuration is the joint positions (no (cos, sin) pairs); "
        f"{regressor})."
    )


def shape_note(robot, model, mimics):
    """The note on a robot's structure and compared frame."""
    parents = [int(model.parents[j]) for j in range(first_joint(robot), model.njoints)]
    if is_floating(robot):
        shape = (f"floating base {robot['base']} (Pinocchio's free flyer root_joint = joint 1), "
                 f"tree of the whole URDF, parents {parents}")
    elif is_tree(robot):
        shape = f"tree (whole URDF below {robot['base']}, parents {parents})"
    else:
        shape = f"chain {robot['base']} -> {robot['tip']}"
    mimic = (
        f"; <mimic> on {', '.join(mimics)} not applied (an independent coordinate on both sides)"
        if mimics else ""
    )
    return (
        f"- {robot['key']}: {shape}; frame: Pinocchio body frame {pin_frame(robot)} = robodyn "
        f"{rd_frame(robot)}_jacobian / {rd_drift(robot)}{mimic}."
    )


def note_lines(robots, models, mimics, pin_runs, rd_runs):
    lines = ["", "Notes:"]
    for robot in robots:
        key = robot["key"]
        world_min, _ = combine([r["timings"]["crba_world"] for r in pin_runs[key]])
        local_min, _ = combine([r["timings"]["crba"] for r in pin_runs[key]])
        lines.append(
            f"- {key}: crba with Convention::WORLD {world_min:.1f} ns (the table uses the default "
            f"Convention::LOCAL, {local_min:.1f} ns); crba fills only the upper triangle of M."
        )
    for robot in robots:
        lines.append(model_note(robot, models[robot["key"]], pin_runs[robot["key"]][0]))
    for robot in robots:
        lines.append(shape_note(robot, models[robot["key"]], mimics[robot["key"]]))
    if any(is_floating(r) for r in robots):
        lines.append(
            "- Floating bases: Pinocchio's free-flyer convention on both sides (v = base linear "
            "and angular velocity in the base frame, tau's first 6 = the base wrench in the base "
            "frame); J and J̇v LOCAL_WORLD_ALIGNED (world axes), A_g linear then angular momentum "
            "about the centre of mass in world axes."
        )
    lines.append(
        "- Pinocchio is used header-only: its algorithms are instantiated in driver.cpp "
        "(g++ -O3 -march=native -DNDEBUG); the model comes from the URDF through the wheel's "
        "Python bindings (buildModelFromUrdf; buildReducedModel for a chain's locked joints, a "
        "tree whole, a floating base on JointModelFreeFlyer) and Pinocchio's text archive."
    )
    features = rd_runs["native"][0]["target_features"]
    lines.append(f"- robodyn[native] was compiled with target features {features}.")
    return lines


def generation_lines(rd_runs, compile_s):
    gen = rd_runs["native"][0]["generation"]
    return [
        "",
        "== Generation and compilation of the complete Panda model (models/panda.toml) ==",
        f"generation (robodyn_codegen::generate_str: parse, derive M, c, g, tau, Y, a, J, J̇q̇, "
        f"emit): min {min(gen['total_ms']):.0f} ms over {len(gen['total_ms'])} runs "
        f"(parse + derivation alone min {min(gen['parse_derive_ms']):.0f} ms); target < 1000 ms"
        + ("" if min(gen["total_ms"]) < 1000 else "  MISSED"),
        f"generated source: {gen['source_bytes']} bytes, {gen['source_lines']} lines",
        "release build of the generated module alone (scratch crate, deps prebuilt, default "
        "target): " + ", ".join(f"{s:.1f} s" for s in compile_s)
        + f" (min {min(compile_s):.1f} s); target < 30 s"
        + ("" if min(compile_s) < 30 else "  MISSED"),
    ]


def compile_time(root, work, name, module_rs, runs):
    """Release build time of one generated module alone (deps built beforehand), in the scratch
    crate WORK/<name>-compile."""
    crate = work / f"{name}-compile"
    (crate / "src").mkdir(parents=True, exist_ok=True)
    runtime = (root / "runtime").resolve()
    (crate / "Cargo.toml").write_text(
        f"# Scratch crate of benches/pinocchio/harness.py: the generated {name} module alone.\n"
        f"[package]\nname = \"{name.replace('_', '-')}-compile-time\"\nversion = \"0.0.0\"\n"
        "edition = \"2024\"\npublish = false\n\n[dependencies]\n"
        f"robodyn = {{ path = {json.dumps(str(runtime))} }}\n\n[workspace]\n"
    )
    env = dict(os.environ)
    env.pop("RUSTFLAGS", None)
    env["CARGO_TARGET_DIR"] = str(crate / "target")
    lib = crate / "src" / "lib.rs"
    lib.write_text("//! Placeholder while the dependencies build.\n")
    run(["cargo", "build", "--release", "--quiet"], work / f"{name}-compile-deps.log", env, crate)
    source = pathlib.Path(module_rs).read_text()
    seconds = []
    for k in range(runs):
        # A different trailing comment each run so cargo rebuilds the crate and nothing else.
        lib.write_text(source + f"\n// run {k} {time.time()}\n")
        t0 = time.perf_counter()
        run(["cargo", "build", "--release", "--quiet"], work / f"{name}-compile-{k}.log", env,
            crate)
        seconds.append(time.perf_counter() - t0)
    return seconds


def random_lines(generated, compile_s):
    """Generation time, size and (for the largest) release build of the random chains."""
    lines = ["", "== Random chains (tests/src/random_chain.rs, generated by the bench) =="]
    for key, g in generated.items():
        lines.append(
            f"{key}: {g['joints']} joints, generated in {g['generation_s']:.2f} s, "
            f"{g['source_bytes']} bytes, {g['source_lines']} lines"
        )
    for key, seconds in compile_s.items():
        lines.append(
            f"release build of the generated {key} module alone (scratch crate, deps prebuilt, "
            "default target): " + ", ".join(f"{s:.1f} s" for s in seconds)
        )
    return lines


def tool_version(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        return "?"


def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def setup_lines(pin_run, work):
    return [
        "",
        "== Setup ==",
        f"CPU: {cpu_model()}, {os.cpu_count()} logical cores",
        f"Pinocchio {pin_run['pinocchio_version']} (PyPI pin), Eigen {pin_run['eigen_version']}; "
        f"{tool_version(['g++', '--version'])}; {tool_version(['rustc', '--version'])}",
        f"states, outputs and logs: {work}",
    ]


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", required=True, type=pathlib.Path, help="repository root")
    ap.add_argument("--work", required=True, type=pathlib.Path, help="scratch directory")
    ap.add_argument("--driver", required=True, type=pathlib.Path, help="compiled driver.cpp")
    ap.add_argument("--samples", type=int, default=2000, help="timed sweeps per function")
    ap.add_argument("--warmup", type=int, default=200, help="untimed sweeps first")
    ap.add_argument("--rounds", type=int, default=3, help="runs of each side, interleaved")
    ap.add_argument("--compile-runs", type=int, default=2, help="builds of the Panda module")
    ap.add_argument("--random-compile-runs", type=int, default=1,
                    help="builds of the largest random chain's module (0: none)")
    ap.add_argument("--no-portable", action="store_true", help="skip the default-target Rust build")
    ap.add_argument(
        "--robots",
        help="comma-separated robot keys to run (default: all of "
        + ", ".join(r["key"] for r in ROBOTS if not is_random(r)) + "; also "
        + ", ".join(r["key"] for r in ROBOTS if is_random(r)) + ")",
    )
    return ap.parse_args()


def selected_robots(spec):
    """The robots named in spec (comma-separated keys), in ROBOTS order; without spec all but
    the random chains."""
    if not spec:
        return [r for r in ROBOTS if not is_random(r)]
    keys = {k.strip() for k in spec.split(",") if k.strip()}
    known = {r["key"] for r in ROBOTS}
    if not keys or keys - known:
        sys.exit(f"--robots: unknown {sorted(keys - known)}; known: {sorted(known)}")
    return [r for r in ROBOTS if r["key"] in keys]


def main():
    args = parse_args()
    robots = selected_robots(args.robots)
    root, work = args.root.resolve(), args.work.resolve()
    states_dir = work / "states"
    states_dir.mkdir(parents=True, exist_ok=True)
    (work / "out").mkdir(parents=True, exist_ok=True)

    random = [r for r in robots if is_random(r)]
    models, mimics = prepare([r for r in robots if not is_random(r)], root, states_dir)
    builds = build_rust(root, work, not args.no_portable, bool(random))
    generated, random_compile_s = {}, {}
    if random:
        generated = write_random_chains(random, builds["native"], work)
        more_models, more_mimics = prepare(random, root, states_dir)
        models.update(more_models)
        mimics.update(more_mimics)
    pin_runs, rd_runs = run_rounds(args, robots, builds, root, work)
    print("timing the release build of the generated Panda module...", flush=True)
    compile_s = compile_time(root, work, "panda", work / "panda.rs", args.compile_runs)
    if random and args.random_compile_runs > 0:
        largest = max(random, key=lambda r: r["random"][0])["key"]
        print(f"timing the release build of the generated {largest} module...", flush=True)
        random_compile_s[largest] = compile_time(
            root, work, largest, work / "random" / f"{largest}.rs", args.random_compile_runs)

    lines, failed = value_lines(robots, pin_runs, rd_runs)
    table, misses = timing_lines(args, robots, pin_runs, rd_runs)
    lines += table
    lines += note_lines(robots, models, mimics, pin_runs, rd_runs)
    lines += generation_lines(rd_runs, compile_s)
    if random:
        lines += random_lines(generated, random_compile_s)
    lines += setup_lines(pin_runs[robots[0]["key"]][0], work)

    report = "\n".join(lines)
    print()
    print(report)
    (work / "report.txt").write_text(report + "\n")
    if misses:
        print("\nTargets missed: " + "; ".join(misses))
    if failed:
        print("\nVALUE CHECK FAILED: the two sides disagree (see above).")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
