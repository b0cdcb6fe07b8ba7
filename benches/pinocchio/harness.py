#!/usr/bin/env python3
"""robodyn against Pinocchio: states, runs, value checks and the timing table.

Called by run.sh (which sets up the virtual environment and compiles driver.cpp); see README.md
next to this file. Steps:

1. Load each URDF with the wheel's bindings (buildModelFromUrdf, buildReducedModel for the
   locked joints) and save it as a Pinocchio text archive WORK/states/<robot>.model.txt for the
   driver; write 64 random states per robot (q uniform in the URDF position limits clipped to
   [-pi, pi], qd in [-2, 2], qdd in [-3, 3]; fixed seeds) to WORK/states/<robot>.txt.
2. Build the Rust bench `compare` of the tests crate twice: with `-C target-cpu=native` (own
   target dir, the like-for-like build against g++ -march=native) and with the default target
   (the repository's target dir).
3. For each round: run the C++ driver for each robot, then both Rust builds, all on the same
   states files; each writes a JSON file with its timings and the values at every state.
4. Check the values (relative Frobenius error per state, max over states, against 1e-9):
   M, tau, g, tool J, classical J̇q̇ between the two sides; robodyn's Y a and Pinocchio's
   Y_std pi against Pinocchio's rnea tau (robodyn's regressor is minimal, so Y itself is not
   compared entry-wise).
5. Time the release build of the generated Panda module alone in a scratch crate under WORK.
6. Print one table: min ns/call over all samples of all rounds, the median of the per-round
   medians, and the ratio Pinocchio / robodyn (of the minima).

Exit status 1 when a value check fails (the table is printed all the same).
"""

import argparse
import json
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

# Chains as in tests/fixtures/urdf/README.md and models/<robot>.toml.
ROBOTS = [
    dict(
        key="panda",
        urdf="tests/fixtures/urdf/panda.urdf",
        base="panda_link0",
        tip="panda_hand",
        locks={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
        seed=2001,
    ),
    dict(
        key="ur5",
        urdf="tests/fixtures/urdf/ur5.urdf",
        base="base_link",
        tip="tool0",
        locks={},
        seed=2002,
    ),
    # Generic geometry: the official URDF writes pi/2 as 1.5708, so nothing folds exactly.
    dict(
        key="xarm7",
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
        urdf="pybullet_data:kuka_iiwa/model.urdf",
        base="lbr_iiwa_link_0",
        tip="lbr_iiwa_link_7",
        locks={},
        seed=2004,
    ),
]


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
    ("jacobian", "tool_jacobian", "computeFrameJacobian / tool_jacobian", 3.0),
    ("drift", "tool_jacobian_dot_qdot", "classical drift / tool_jacobian_dot_qdot", 3.0),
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


def write_states(robot, root, out_dir):
    model = reduced_model(str(urdf_path(robot, root)), robot["locks"])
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

    models = {}
    for robot in ROBOTS:
        _, models[robot["key"]] = write_states(robot, root, states_dir)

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
                "--tip", robot["tip"], "--states", str(states_dir / f"{key}.txt"),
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
                f"{key:<6} robodyn[{name}] vs Pinocchio: "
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
    head = f"{'function (Pinocchio / robodyn)':<42} {'robot':<6} {'Pinocchio':>16} {'robodyn':>16} {'ratio':>6} {'target':>7}"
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
                f"{label:<42} {key:<6} {pmin:>7.1f} ({pmed:>6.1f}) {nmin:>7.1f} ({nmed:>6.1f}) "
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
            f"joint, so Pinocchio's configuration is the joint angles (no (cos, sin) pairs); "
            f"Pinocchio's regressor is {m.nv} x {pin_runs[robot['key']][0]['regressor_columns']} "
            f"(standard parameters)."
        )
    lines.append(
        "- Pinocchio is used header-only: its algorithms are instantiated in driver.cpp "
        "(g++ -O3 -march=native -DNDEBUG); the model comes from the URDF through the wheel's "
        "Python bindings (buildModelFromUrdf, buildReducedModel) and Pinocchio's text archive."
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
