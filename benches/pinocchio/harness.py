#!/usr/bin/env python3
"""robodyn against Pinocchio: states, runs, value checks and the timing table.

Called by run.sh (which sets up the virtual environment and compiles driver.cpp); see README.md
next to this file. Steps:

1. Load each URDF with the wheel's bindings (a chain: buildModelFromUrdf, buildReducedModel for
   the locked joints; a tree: buildModelFromUrdf of the whole URDF, nothing locked or reduced)
   and save it as a Pinocchio text archive WORK/states/<robot>.model.txt for the driver. Refuse
   (exit before any timing) unless Pinocchio's joints, turned into identifiers as `robodyn
   import` does, are the model file's coordinates in order, with the same parents, every movable
   URDF joint (a <mimic> one too) is one independent coordinate, and the compared frame hangs on
   the same joint on both sides. Write 64 random states per robot (q uniform in the URDF
   position limits clipped to [-pi, pi], qd in [-2, 2], qdd in [-3, 3]; fixed seeds) to
   WORK/states/<robot>.txt.
2. Build the Rust bench `compare` of the tests crate twice: with `-C target-cpu=native` (own
   target dir, the like-for-like build against g++ -march=native) and with the default target
   (the repository's target dir).
3. For each round: run the C++ driver for each robot, then both Rust builds, all on the same
   states files; each writes a JSON file with its timings and the values at every state.
4. Check the values (relative Frobenius error per state, max over states, against 1e-9):
   M, tau, g, the frame's J and classical J̇q̇ (a chain's tool, a tree's fingertip), dtau/dq,
   aba, dqdd/dq between the two sides; robodyn's Y a and Pinocchio's
   Y_std pi against Pinocchio's rnea tau (robodyn's regressor is minimal, so Y itself is not
   compared entry-wise).
5. Time the release build of the generated Panda module alone in a scratch crate under WORK.
6. Print one table: min ns/call over all samples of all rounds, the median of the per-round
   medians, and the ratio Pinocchio / robodyn (of the minima).

Exit status 1 when a value check fails (the table is printed all the same).
"""

import argparse
import json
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
# robodyn frame of the same name turned into an identifier. `model` is the model file the
# generated code comes from (coordinates, parents and the frame are checked against it).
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


def pin_frame(robot):
    """The Pinocchio body frame whose Jacobian and drift are compared."""
    return robot["frame"] if is_tree(robot) else robot["tip"]


def rd_frame(robot):
    """The robodyn frame compared with pin_frame (its `<frame>_jacobian` is timed)."""
    return identifier(robot["frame"]) if is_tree(robot) else "tool"


def urdf_path(robot, root):
    """The robot's URDF: a path under the repository, or `package:path` inside an installed
    Python package (pybullet_data)."""
    spec = robot["urdf"]
    if ":" in spec:
        package, rel = spec.split(":", 1)
        import importlib.util

        found = importlib.util.find_spec(package)
        if found is None or not found.submodule_search_locations:
            sys.exit(f"{robot['key']}: Python package {package} not installed (run.sh installs it)")
        return pathlib.Path(list(found.submodule_search_locations)[0]) / rel
    return root / spec

# (Pinocchio timing key, robodyn timing key, label, target ratio)
FUNCTIONS = [
    ("crba", "mass_matrix", "crba / mass_matrix", 4.0),
    ("rnea", "inverse_dynamics", "rnea / inverse_dynamics", 4.0),
    ("gravity", "gravity", "computeGeneralizedGravity / gravity", 4.0),
    # robodyn's timing keys tool_jacobian and tool_jacobian_dot_qdot are the compared frame's
    # functions: tool_* on a chain, e.g. link_3_0_tip_* on a tree.
    ("jacobian", "tool_jacobian", "computeFrameJacobian / <frame>_jacobian", 3.0),
    ("drift", "tool_jacobian_dot_qdot", "classical drift / <frame>_jacobian_dot_qdot", 3.0),
    ("regressor", "regressor", "computeJointTorqueRegressor / regressor", 5.0),
    ("rnea_derivatives", "inverse_dynamics_derivatives",
     "computeRNEADerivatives / inverse_dynamics_derivatives", 3.0),
    ("gravity_derivatives", "gravity_derivative",
     "computeGeneralizedGravityDerivatives / gravity_derivative", 4.0),
    ("minverse", "mass_matrix_inverse", "computeMinverse / mass_matrix_inverse", 3.0),
    ("aba", "forward_dynamics", "aba / forward_dynamics", 3.0),
    ("aba_derivatives", "forward_dynamics_derivatives",
     "computeABADerivatives / forward_dynamics_derivatives", 3.0),
]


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
    """A chain: the URDF with its locked joints reduced away; a tree: the whole URDF."""
    urdf = str(urdf_path(robot, root))
    if not is_tree(robot):
        return reduced_model(urdf, robot["locks"])
    if robot["locks"]:
        sys.exit(f"{robot['key']}: a tree is timed whole (no locks)")
    # mimic=False (the default, spelled out): a <mimic> joint is an independent coordinate.
    return pin.buildModelFromUrdf(urdf, mimic=False)


def refuse(robot, message):
    sys.exit(f"{robot['key']}: {message}; refusing to time")


def check_structure(robot, root, model):
    """Pinocchio's model against the URDF and the robodyn model file, before anything is timed.

    Returns the URDF joints carrying a <mimic> that are coordinates of the model."""
    key = robot["key"]
    # Every movable URDF joint (not locked) is one coordinate of Pinocchio's model, none mimicked.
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
    names = list(model.names[1:])
    if sorted(names) != sorted(movable):
        refuse(robot, f"Pinocchio's joints {names} are not the URDF's movable joints {movable}")
    if model.nv != len(movable):
        refuse(robot, f"Pinocchio's nv = {model.nv} for {len(movable)} movable URDF joints "
               f"(a <mimic> applied?)")
    if getattr(model, "mimicking_joints", None) is not None and len(model.mimicking_joints):
        refuse(robot, f"Pinocchio applied a <mimic> ({list(model.mimicking_joints)})")
    if any(model.joints[j].nv != 1 for j in range(1, model.njoints)):
        refuse(robot, "a joint of Pinocchio's model is not one-dof")
    # The model file: coordinates (joints in file order), parents and the compared frame.
    spec = tomllib.loads((root / robot["model"]).read_text())
    joints = spec.get("joints", [])
    file_names = [j["name"] for j in joints]
    ids = [identifier(n) for n in names]
    if ids != file_names:
        refuse(robot, f"Pinocchio's joint order {names} (identifiers {ids}) is not the "
               f"coordinate order of {robot['model']} {file_names}")
    if any("motor" in j for j in joints):
        refuse(robot, f"{robot['model']} has motors (extra coordinates)")
    for i, j in enumerate(joints):
        parent = j.get("parent", file_names[i - 1] if i else "base")
        want = model.parents[i + 1]
        want_name = "base" if want == 0 else ids[want - 1]
        if parent != want_name:
            refuse(robot, f"joint {names[i]}: parent {want_name} in Pinocchio, {parent} in "
                   f"{robot['model']}")
    if not model.existFrame(pin_frame(robot), pin.FrameType.BODY):
        refuse(robot, f"no body frame {pin_frame(robot)} in Pinocchio's model")
    fjoint = model.frames[model.getFrameId(pin_frame(robot), pin.FrameType.BODY)].parentJoint
    frames = {f["name"]: f for f in spec.get("frames", [])}
    if rd_frame(robot) not in frames:
        refuse(robot, f"no frame {rd_frame(robot)} in {robot['model']}")
    want = "base" if fjoint == 0 else ids[fjoint - 1]
    if frames[rd_frame(robot)]["parent"] != want:
        refuse(robot, f"frame {rd_frame(robot)} hangs on {frames[rd_frame(robot)]['parent']}, "
               f"Pinocchio's {pin_frame(robot)} on {want}")
    return mimics


def write_states(robot, root, out_dir):
    model = load_model(robot, root)
    if model.nq != model.nv:
        sys.exit(f"{robot['key']}: nq != nv (continuous joints would need (cos, sin))")
    lo = np.maximum(model.lowerPositionLimit, -np.pi)
    hi = np.minimum(model.upperPositionLimit, np.pi)
    bad = ~(np.isfinite(lo) & np.isfinite(hi) & (hi > lo))
    lo[bad], hi[bad] = -np.pi, np.pi
    rng = np.random.default_rng(robot["seed"])
    names = list(model.names[1:])
    lines = [
        f"robot {robot['key']}",
        f"joints {model.nv} " + " ".join(names),
        f"states {N_STATES}",
    ]
    for _ in range(N_STATES):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-2.0, 2.0, model.nv)
        qdd = rng.uniform(-3.0, 3.0, model.nv)
        lines.append(" ".join(repr(float(x)) for x in np.concatenate([q, qd, qdd])))
    path = out_dir / f"{robot['key']}.txt"
    path.write_text("\n".join(lines) + "\n")
    # The model for the C++ driver, in Pinocchio's own text archive (exact round trip, checked).
    model_path = out_dir / f"{robot['key']}.model.txt"
    model.saveToText(str(model_path))
    reloaded = pin.Model()
    reloaded.loadFromText(str(model_path))
    if not reloaded == model:
        sys.exit(f"{robot['key']}: the model does not survive saveToText/loadFromText")
    return path, model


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


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


def check_values(pin_vals, rd_vals):
    """Max relative error over states, per quantity."""
    worst = {k: 0.0 for k in ["M", "tau", "g", "J", "Jdot_qd", "dtau_dq", "qdd_forward",
                              "dqdd_dq", "Y a = tau", "Y_std pi = tau"]}
    if len(pin_vals) != len(rd_vals):
        sys.exit("the two sides report different numbers of states")
    for p, r in zip(pin_vals, rd_vals):
        for k in ["M", "tau", "g", "J", "Jdot_qd", "dtau_dq", "qdd_forward", "dqdd_dq"]:
            worst[k] = max(worst[k], rel_err(r[k], p[k]))
        worst["Y a = tau"] = max(worst["Y a = tau"], rel_err(r["regressor_tau"], p["tau"]))
        worst["Y_std pi = tau"] = max(worst["Y_std pi = tau"], rel_err(p["regressor_tau"], p["tau"]))
    return worst


def combine(timings):
    """Min of the per-round minima and median of the per-round medians."""
    return (
        min(t["min_ns"] for t in timings),
        statistics.median(t["median_ns"] for t in timings),
    )


def compile_time(root, work, panda_rs, runs):
    """Release build time of the generated Panda module alone (deps built beforehand)."""
    crate = work / "panda-compile"
    (crate / "src").mkdir(parents=True, exist_ok=True)
    runtime = (root / "runtime").resolve()
    (crate / "Cargo.toml").write_text(
        "# Scratch crate of benches/pinocchio/harness.py: the generated Panda module alone.\n"
        "[package]\nname = \"panda-compile-time\"\nversion = \"0.0.0\"\nedition = \"2024\"\n"
        "publish = false\n\n[dependencies]\n"
        f"robodyn = {{ path = {json.dumps(str(runtime))} }}\n\n[workspace]\n"
    )
    env = dict(os.environ)
    env.pop("RUSTFLAGS", None)
    env["CARGO_TARGET_DIR"] = str(crate / "target")
    lib = crate / "src" / "lib.rs"
    lib.write_text("//! Placeholder while the dependencies build.\n")
    run(["cargo", "build", "--release", "--quiet"], work / "panda-compile-deps.log", env, crate)
    source = panda_rs.read_text()
    seconds = []
    for k in range(runs):
        # A different trailing comment each run so cargo rebuilds the crate and nothing else.
        lib.write_text(source + f"\n// run {k} {time.time()}\n")
        t0 = time.perf_counter()
        run(["cargo", "build", "--release", "--quiet"], work / f"panda-compile-{k}.log", env, crate)
        seconds.append(time.perf_counter() - t0)
    return seconds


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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", required=True, type=pathlib.Path, help="repository root")
    ap.add_argument("--work", required=True, type=pathlib.Path, help="scratch directory")
    ap.add_argument("--driver", required=True, type=pathlib.Path, help="compiled driver.cpp")
    ap.add_argument("--samples", type=int, default=2000, help="timed sweeps per function")
    ap.add_argument("--warmup", type=int, default=200, help="untimed sweeps first")
    ap.add_argument("--rounds", type=int, default=3, help="runs of each side, interleaved")
    ap.add_argument("--compile-runs", type=int, default=2, help="builds of the Panda module")
    ap.add_argument("--no-portable", action="store_true", help="skip the default-target Rust build")
    args = ap.parse_args()
    root, work = args.root.resolve(), args.work.resolve()
    states_dir = work / "states"
    out_dir = work / "out"
    states_dir.mkdir(parents=True, exist_ok=True)
    out_dir.mkdir(parents=True, exist_ok=True)

    models, mimics = {}, {}
    for robot in ROBOTS:
        _, models[robot["key"]] = write_states(robot, root, states_dir)
        mimics[robot["key"]] = check_structure(robot, root, models[robot["key"]])
    kw = max(len(r["key"]) for r in ROBOTS)

    print("building the Rust bench (target-cpu=native, then default target)...", flush=True)
    builds = {}
    env = dict(os.environ)
    env["RUSTFLAGS"] = (env.get("RUSTFLAGS", "") + " -C target-cpu=native").strip()
    env["CARGO_TARGET_DIR"] = str(work / "cargo-native")
    builds["native"] = cargo_bench_executable(root, env, work / "cargo-native.log")
    if not args.no_portable:
        env = dict(os.environ)
        env.pop("RUSTFLAGS", None)
        builds["default"] = cargo_bench_executable(root, env, work / "cargo-default.log")

    pin_runs = {r["key"]: [] for r in ROBOTS}
    rd_runs = {b: [] for b in builds}
    for rnd in range(args.rounds):
        print(f"round {rnd + 1}/{args.rounds}...", flush=True)
        for robot in ROBOTS:
            key = robot["key"]
            out = out_dir / f"pinocchio-{key}-{rnd}.json"
            cmd = [
                str(args.driver), "--model", str(states_dir / f"{key}.model.txt"),
                "--base", robot["base"],
                "--frame", pin_frame(robot), "--states", str(states_dir / f"{key}.txt"),
                "--out", str(out), "--samples", str(args.samples), "--warmup", str(args.warmup),
            ]
            run(cmd, work / f"driver-{key}.log")
            pin_runs[key].append(json.loads(out.read_text()))
        for name, exe in builds.items():
            out = out_dir / f"robodyn-{name}-{rnd}.json"
            env = dict(os.environ)
            env.update(
                ROBODYN_COMPARE_STATES=str(states_dir),
                ROBODYN_COMPARE_JSON=str(out),
                ROBODYN_COMPARE_SAMPLES=str(args.samples),
                ROBODYN_COMPARE_WARMUP=str(args.warmup),
                ROBODYN_COMPARE_PANDA_RS=str(work / "panda.rs"),
                ROBODYN_COMPARE_GENERATIONS="1" if rnd else "3",
            )
            run([exe], work / f"robodyn-{name}.log", env, root)
            rd_runs[name].append(json.loads(out.read_text()))

    print("timing the release build of the generated Panda module...", flush=True)
    compile_s = compile_time(root, work, work / "panda.rs", args.compile_runs)

    # ---- checks ----
    failed = False
    lines = []
    lines.append("== Values (max over %d states of |a - b|_F / |b|_F, tolerance %.0e) ==" % (N_STATES, TOL))
    for robot in ROBOTS:
        key = robot["key"]
        p_vals = pin_runs[key][0]["values"]
        for name in builds:
            worst = check_values(p_vals, rd_runs[name][0]["robots"][key]["values"])
            bad = [k for k, v in worst.items() if not v <= TOL]
            failed |= bool(bad)
            lines.append(
                f"{key:<{kw}} robodyn[{name}] vs Pinocchio: "
                + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
                + ("  FAILED: " + ", ".join(bad) if bad else "  ok")
            )

    # ---- table ----
    first = pin_runs[ROBOTS[0]["key"]][0]
    lines.append("")
    lines.append(
        f"== Timing: ns per call, min over {args.rounds} rounds x {args.samples} sweeps of "
        f"{N_STATES} states (median of the per-round medians in parentheses) =="
    )
    has_default = "default" in builds
    lw = max(len(f[2]) for f in FUNCTIONS)
    head = f"{'function (Pinocchio / robodyn)':<{lw}} {'robot':<{kw}} {'Pinocchio':>16} {'robodyn':>16} {'ratio':>6} {'target':>7}"
    if has_default:
        head += f" {'robodyn x86-64':>16} {'ratio':>6}"
    lines.append(head)
    lines.append("-" * len(head))
    misses = []
    for pkey, rkey, label, target in FUNCTIONS:
        for robot in ROBOTS:
            key = robot["key"]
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
    lines.append("")
    lines.append("Notes:")
    for robot in ROBOTS:
        key = robot["key"]
        world_min, _ = combine([r["timings"]["crba_world"] for r in pin_runs[key]])
        local_min, _ = combine([r["timings"]["crba"] for r in pin_runs[key]])
        lines.append(
            f"- {key}: crba with Convention::WORLD {world_min:.1f} ns (the table uses the default "
            f"Convention::LOCAL, {local_min:.1f} ns); crba fills only the upper triangle of M."
        )
    for robot in ROBOTS:
        m = models[robot["key"]]
        kinds = sorted({m.joints[j].shortname() for j in range(1, m.njoints)})
        lines.append(
            f"- {robot['key']}: nq = nv = {m.nv}, joint types {', '.join(kinds)}: no continuous "
            f"joint, so Pinocchio's configuration is the joint positions (no (cos, sin) pairs); "
            f"Pinocchio's regressor is {m.nv} x {pin_runs[robot['key']][0]['regressor_columns']} "
            f"(standard parameters)."
        )
    for robot in ROBOTS:
        m = models[robot["key"]]
        shape = (
            f"tree (whole URDF below {robot['base']}, parents "
            f"{[int(m.parents[j]) for j in range(1, m.njoints)]})"
            if is_tree(robot) else f"chain {robot['base']} -> {robot['tip']}"
        )
        mimic = (
            f"; <mimic> on {', '.join(mimics[robot['key']])} not applied (an independent "
            f"coordinate on both sides)" if mimics[robot["key"]] else ""
        )
        lines.append(
            f"- {robot['key']}: {shape}; frame: Pinocchio body frame {pin_frame(robot)} = "
            f"robodyn {rd_frame(robot)}_jacobian / {rd_frame(robot)}_jacobian_dot_qdot{mimic}."
        )
    lines.append(
        "- Pinocchio is used header-only: its algorithms are instantiated in driver.cpp "
        "(g++ -O3 -march=native -DNDEBUG); the model comes from the URDF through the wheel's "
        "Python bindings (buildModelFromUrdf; buildReducedModel for a chain's locked joints, a "
        "tree whole) and Pinocchio's text archive."
    )
    lines.append(f"- robodyn[native] was compiled with target features {rd_runs['native'][0]['target_features']}.")

    gen = rd_runs["native"][0]["generation"]
    lines.append("")
    lines.append("== Generation and compilation of the complete Panda model (models/panda.toml) ==")
    lines.append(
        f"generation (robodyn_codegen::generate_str: parse, derive M, c, g, tau, Y, a, J, J̇q̇, emit): "
        f"min {min(gen['total_ms']):.0f} ms over {len(gen['total_ms'])} runs "
        f"(parse + derivation alone min {min(gen['parse_derive_ms']):.0f} ms); target < 1000 ms"
        + ("" if min(gen["total_ms"]) < 1000 else "  MISSED")
    )
    lines.append(f"generated source: {gen['source_bytes']} bytes, {gen['source_lines']} lines")
    lines.append(
        "release build of the generated module alone (scratch crate, deps prebuilt, default target): "
        + ", ".join(f"{s:.1f} s" for s in compile_s)
        + f" (min {min(compile_s):.1f} s); target < 30 s"
        + ("" if min(compile_s) < 30 else "  MISSED")
    )

    lines.append("")
    lines.append("== Setup ==")
    lines.append(f"CPU: {cpu_model()}, {os.cpu_count()} logical cores")
    lines.append(
        f"Pinocchio {first['pinocchio_version']} (PyPI pin), Eigen {first['eigen_version']}; "
        f"{tool_version(['g++', '--version'])}; {tool_version(['rustc', '--version'])}"
    )
    lines.append(f"states, outputs and logs: {work}")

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
