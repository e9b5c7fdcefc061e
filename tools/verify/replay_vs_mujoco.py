#!/usr/bin/env python3
"""Independent cross-check of armloop's rigid-arm integrator (arm_model::Arm::integrate,
used by `plant-emulator replay`) against MuJoCo.

Sub-commands
  gen        write a reproducible torque profile CSV (t,tau1,tau2; sum of sines + steps,
             seeded, scaled to the arm's inertia and gravity load)
  check      simulate the arm TOML in MuJoCo under TAU.csv and compare q1, q2 at every row
             with a TRAJ.csv written by `plant-emulator replay`; exit 1 if above --tol
  self-test  without any armloop binary: integrate the same profile with a plain numpy RK4 of
             the SEEDS-SPEC §0.2 equations and compare that with MuJoCo, for the arm as given
             and for its damping-free / gravity-free variants; exit 1 if above --tol

CSV conventions (the replay contract)
  TAU.csv   header t,tau1,tau2 (s, N m); row i's torque acts on [t_i, t_{i+1}) (zero-order hold)
  TRAJ.csv  header t,q1,q2,dq1,dq2 (s, rad, rad/s, frame A); one row per TAU row;
            row i = state at t_i, row 0 = the initial state --x0

Angles are frame A (q1 from +x, counter-clockwise, q2 relative to link 1, gravity along -y).
Write a negative --x0 with '=': --x0=-0.5,1.0,0,0 (argparse would read it as an option).

Requires python3 >= 3.11 (tomllib), numpy, mujoco:  pip install mujoco numpy
Exit codes: 0 pass, 1 above tolerance, 2 bad input.
"""

import argparse
import csv
import math
import sys
import tomllib

import numpy as np

try:
    import mujoco
except ImportError:  # pragma: no cover - a message beats a traceback
    sys.exit("replay_vs_mujoco.py: the PyPI package 'mujoco' is missing: pip install mujoco numpy")

# MuJoCo refuses bodies with any principal inertia below mjMINVAL (1e-15), so a point mass
# (inertia = 0, e.g. the Micro-Box arm) gets this much: ~1e-11 of the Micro-Box M22, which
# shows as ~3e-10 rad after 2 s of the gen profile (measured; exact in the numpy reference).
INERTIA_FLOOR = 1e-14  # kg m^2

LINK_KEYS = ("length", "mass", "com", "inertia", "damping")


class InputError(Exception):
    """Bad file or argument: printed, exit code 2."""


# ----------------------------------------------------------------------------- inputs


def load_arm(path):
    """The arm TOML (scenarios/arms/*.toml shape) as a dict with exactly two links."""
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise InputError(f"{path}: {e}") from e
    links = doc.get("link")
    if not isinstance(links, list) or len(links) != 2:
        raise InputError(f"{path}: link: exactly 2 [[link]] tables are required")
    for n, link in enumerate(links):
        for key in LINK_KEYS:
            if not isinstance(link.get(key), (int, float)):
                raise InputError(f"{path}: link[{n}].{key}: missing or not a number")
    if not isinstance(doc.get("gravity"), (int, float)):
        raise InputError(f"{path}: gravity: missing or not a number")
    return {
        "name": doc.get("name", "?"),
        "gravity": float(doc["gravity"]),
        "link": [{k: float(link[k]) for k in LINK_KEYS} for link in links],
    }


def variant(arm, damping=True, gravity=True):
    """A copy of the arm with damping and/or gravity removed."""
    out = {"name": arm["name"], "gravity": arm["gravity"] if gravity else 0.0,
           "link": [dict(link) for link in arm["link"]]}
    if not damping:
        for link in out["link"]:
            link["damping"] = 0.0
    return out


def read_csv(path, header):
    """Numeric CSV with exactly this header, as an (N, len(header)) float array."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise InputError(f"{path}: {e}") from e
    if not rows or [h.strip() for h in rows[0]] != list(header):
        raise InputError(f"{path}: header must be {','.join(header)}")
    data = []
    for lineno, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            values = [float(v) for v in row]
        except ValueError as e:
            raise InputError(f"{path}:{lineno}: {e}") from e
        if len(values) != len(header):
            raise InputError(f"{path}:{lineno}: {len(values)} fields, expected {len(header)}")
        data.append(values)
    if not data:
        raise InputError(f"{path}: no data rows")
    return np.array(data, dtype=float)


def parse_x0(text):
    try:
        x0 = [float(v) for v in text.split(",")]
    except ValueError as e:
        raise InputError(f"--x0 {text!r}: {e}") from e
    if len(x0) != 4:
        raise InputError(f"--x0 {text!r}: need Q1,Q2,DQ1,DQ2")
    return np.array(x0)


def substeps(t, timestep):
    """Integer number of timesteps in each row interval [t_i, t_{i+1})."""
    dt = np.diff(t)
    n = np.rint(dt / timestep).astype(int)
    if np.any(n < 1) or np.any(np.abs(n * timestep - dt) > 1e-9):
        raise InputError(f"row intervals must be positive multiples of the timestep {timestep} s")
    return n


# ----------------------------------------------------------------------------- MuJoCo


def mjcf(arm, timestep):
    """MJCF of the planar 2R arm: hinges about z in the x-y plane, q = 0 along +x (frame A).

    Every default that could leak in is pinned: no geoms (so no contacts), contact and
    constraint solver disabled, no joint limits, armature, friction loss or springs, no
    actuators (torque goes in through qfrc_applied), gravity (0, -g, 0), RK4.
    Inertia: izz is the link's inertia about its COM; ixx = iyy = izz/2 (+ floor) is the flat
    plate value that satisfies MuJoCo's triangle inequality ixx + iyy >= izz, and cannot
    affect planar motion (the angular velocity stays along z, a principal axis).
    """
    def body(n, pos_x, inner=""):
        link = arm["link"][n]
        izz = max(link["inertia"], INERTIA_FLOOR)
        ixy = izz / 2 + INERTIA_FLOOR
        return (
            f'<body name="link{n + 1}" pos="{pos_x!r} 0 0">'
            f'<joint name="q{n + 1}" type="hinge" axis="0 0 1" pos="0 0 0" '
            f'damping="{link["damping"]!r}" armature="0" frictionloss="0" stiffness="0" '
            f'limited="false"/>'
            f'<inertial pos="{link["com"]!r} 0 0" mass="{link["mass"]!r}" '
            f'diaginertia="{ixy!r} {ixy!r} {izz!r}"/>'
            f"{inner}</body>"
        )

    tree = body(0, 0.0, body(1, arm["link"][0]["length"]))
    return f"""<mujoco model="armloop-{arm['name']}">
  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>
  <option timestep="{timestep!r}" integrator="RK4" gravity="0 {-arm['gravity']!r} 0">
    <flag contact="disable" constraint="disable" limit="disable" frictionloss="disable"
          spring="disable" actuation="disable" gravity="enable" damper="enable"/>
  </option>
  <worldbody>{tree}</worldbody>
</mujoco>"""


def build_model(arm, timestep):
    model = mujoco.MjModel.from_xml_string(mjcf(arm, timestep))
    # Belt and braces: the conventions this comparison relies on.
    assert model.nq == 2 and model.nv == 2 and model.nu == 0
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert np.all(model.dof_armature == 0) and np.all(model.dof_frictionloss == 0)
    assert np.allclose(model.dof_damping, [link["damping"] for link in arm["link"]], rtol=0, atol=0)
    assert np.all(model.jnt_stiffness == 0) and not np.any(model.jnt_limited)
    return model


def simulate_mujoco(arm, t, tau, x0, timestep):
    """State (q1, q2, dq1, dq2) at every t_i, tau[i] held on [t_i, t_{i+1})."""
    model = build_model(arm, timestep)
    data = mujoco.MjData(model)
    data.qpos[:] = x0[:2]
    data.qvel[:] = x0[2:]
    mujoco.mj_forward(model, data)
    n_steps = substeps(t, timestep)
    out = np.empty((len(t), 4))
    for i in range(len(t)):
        out[i, :2] = data.qpos
        out[i, 2:] = data.qvel
        if i + 1 < len(t):
            data.qfrc_applied[:] = tau[i]
            for _ in range(n_steps[i]):
                mujoco.mj_step(model, data)
    return out


# ----------------------------------------------------------------------------- numpy RK4


def numpy_rhs(arm):
    """x' = f(x, tau) of SEEDS-SPEC §0.2 (general links, frame A), x = (q1, q2, dq1, dq2)."""
    (l1, m1, a1, i1, b1), (_, m2, a2, i2, b2) = (
        tuple(link[k] for k in LINK_KEYS) for link in arm["link"])
    g = arm["gravity"]

    def f(x, tau):
        q1, q2, w1, w2 = x
        c2, s2 = math.cos(q2), math.sin(q2)
        m11 = i1 + i2 + m1 * a1**2 + m2 * (l1**2 + a2**2 + 2 * l1 * a2 * c2)
        m12 = i2 + m2 * (a2**2 + l1 * a2 * c2)
        m22 = i2 + m2 * a2**2
        h = m2 * l1 * a2 * s2
        cq = (-h * (2 * w1 * w2 + w2**2), h * w1**2)
        c1, c12 = math.cos(q1), math.cos(q1 + q2)
        grav = (g * (m1 * a1 + m2 * l1) * c1 + m2 * g * a2 * c12, m2 * g * a2 * c12)
        r1 = tau[0] - cq[0] - grav[0] - b1 * w1
        r2 = tau[1] - cq[1] - grav[1] - b2 * w2
        det = m11 * m22 - m12 * m12
        return np.array([w1, w2, (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det])

    return f


def simulate_numpy(arm, t, tau, x0, timestep):
    """Classical RK4 with the same step as MuJoCo, same zero-order hold."""
    f = numpy_rhs(arm)
    n_steps = substeps(t, timestep)
    x = np.array(x0, dtype=float)
    out = np.empty((len(t), 4))
    for i in range(len(t)):
        out[i] = x
        if i + 1 < len(t):
            u = tau[i]
            h = (t[i + 1] - t[i]) / n_steps[i]
            for _ in range(n_steps[i]):
                k1 = f(x, u)
                k2 = f(x + 0.5 * h * k1, u)
                k3 = f(x + 0.5 * h * k2, u)
                k4 = f(x + h * k3, u)
                x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return out


# ----------------------------------------------------------------------------- profile


def torque_profile(arm, seed=1, duration=2.0, rate=1000.0):
    """Sum of three sines plus two steps per joint, scaled to the arm.

    Per joint the scale is (inertia about the joint axis) * 30 rad/s^2 plus half the largest
    gravity torque, so every arm moves by order-one radians in 2 s, through gravity and
    Coriolis-dominated regimes alike, without the torque being negligible or absurd.
    """
    rng = np.random.default_rng(seed)
    (l1, m1, a1, i1, _), (_, m2, a2, i2, _) = (
        tuple(link[k] for k in LINK_KEYS) for link in arm["link"])
    g = arm["gravity"]
    inertia = np.array([i1 + m1 * a1**2 + i2 + m2 * (l1 + a2) ** 2, i2 + m2 * a2**2])
    g_max = np.array([g * (m1 * a1 + m2 * l1 + m2 * a2), g * m2 * a2])
    scale = 30.0 * inertia + 0.5 * g_max
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    tau = np.zeros((n, 2))
    for j in range(2):
        for _ in range(3):
            amp = scale[j] * rng.uniform(0.2, 0.6)
            freq = rng.uniform(0.3, 4.0)
            phase = rng.uniform(0, 2 * math.pi)
            tau[:, j] += amp * np.sin(2 * math.pi * freq * t + phase)
        for _ in range(2):
            t_step = rng.uniform(0.1, duration - 0.1)
            tau[:, j] += np.where(t >= t_step, scale[j] * rng.uniform(-0.5, 0.5), 0.0)
    return t, tau


def write_csv(path, header, columns):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for row in zip(*columns):
            w.writerow([repr(float(v)) for v in row])


# ----------------------------------------------------------------------------- commands


def max_errors(a, b):
    """Max abs difference per column (q1, q2, dq1, dq2)."""
    return np.max(np.abs(a - b), axis=0)


def cmd_gen(args):
    arm = load_arm(args.arm)
    t, tau = torque_profile(arm, args.seed, args.duration, args.rate)
    write_csv(args.out, ["t", "tau1", "tau2"], [t, tau[:, 0], tau[:, 1]])
    print(f"wrote {args.out}: {len(t)} rows, {args.duration} s at {args.rate} Hz, seed {args.seed}, "
          f"|tau| max = {np.max(np.abs(tau), axis=0)} N m")
    return 0


def cmd_check(args):
    arm = load_arm(args.arm)
    tau_rows = read_csv(args.torques, ["t", "tau1", "tau2"])
    traj = read_csv(args.traj, ["t", "q1", "q2", "dq1", "dq2"])
    x0 = parse_x0(args.x0)
    if len(traj) != len(tau_rows):
        raise InputError(f"{args.traj}: {len(traj)} rows, but {args.torques} has {len(tau_rows)}")
    t = tau_rows[:, 0]
    if np.max(np.abs(traj[:, 0] - t)) > 1e-9:
        raise InputError(f"{args.traj}: its t column differs from {args.torques}'s")
    if np.max(np.abs(traj[0, 1:] - x0)) > 1e-12:
        raise InputError(f"{args.traj}: row 0 is not the initial state --x0 {args.x0}")
    ref = simulate_mujoco(arm, t, tau_rows[:, 1:], x0, args.timestep)
    err = max_errors(traj[:, 1:], ref)
    worst_row = int(np.argmax(np.max(np.abs(traj[:, 1:3] - ref[:, :2]), axis=1)))
    print(f"arm {arm['name']} ({args.arm}): {len(t)} rows, MuJoCo RK4 dt = {args.timestep} s")
    print(f"max |q1 - q1_mujoco| = {err[0]:.3e} rad")
    print(f"max |q2 - q2_mujoco| = {err[1]:.3e} rad")
    print(f"max |dq - dq_mujoco| = {err[2]:.3e}, {err[3]:.3e} rad/s (informative)")
    print(f"worst row {worst_row} (t = {t[worst_row]!r} s)")
    ok = max(err[0], err[1]) <= args.tol
    print(f"{'PASS' if ok else 'FAIL'}: tolerance {args.tol:g} rad")
    return 0 if ok else 1


def cmd_self_test(args):
    base = load_arm(args.arm)
    x0 = parse_x0(args.x0)
    if args.torques:
        rows = read_csv(args.torques, ["t", "tau1", "tau2"])
        t, tau = rows[:, 0], rows[:, 1:]
    else:
        t, tau = torque_profile(base, args.seed)
    cases = {}
    for label, d, g in [("as given", True, True), ("no damping", False, True),
                        ("no gravity", True, False), ("no damping, no gravity", False, False)]:
        arm = variant(base, damping=d, gravity=g)
        key = (arm["gravity"], tuple(link["damping"] for link in arm["link"]))
        cases.setdefault(key, (label, arm))
    print(f"self-test {base['name']} ({args.arm}): numpy RK4 of SEEDS-SPEC §0.2 vs MuJoCo RK4, "
          f"{len(t)} rows, dt = {args.timestep} s, x0 = {[float(v) for v in x0]}")
    worst = 0.0
    for label, arm in cases.values():
        ref = simulate_mujoco(arm, t, tau, x0, args.timestep)
        mine = simulate_numpy(arm, t, tau, x0, args.timestep)
        err = max_errors(mine, ref)
        travel = np.max(np.abs(ref[:, :2] - ref[0, :2]), axis=0)
        worst = max(worst, err[0], err[1])
        print(f"  {label:24s} g = {arm['gravity']:<5g} b = "
              f"({arm['link'][0]['damping']:g}, {arm['link'][1]['damping']:g}): "
              f"max err q1 {err[0]:.2e}, q2 {err[1]:.2e} rad; "
              f"dq1 {err[2]:.2e}, dq2 {err[3]:.2e} rad/s; travel {travel[0]:.2f}, {travel[1]:.2f} rad")
    ok = worst <= args.tol
    print(f"{'PASS' if ok else 'FAIL'}: worst joint-angle difference {worst:.3e} rad, tolerance {args.tol:g}")
    return 0 if ok else 1


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)

    g = sub.add_parser("gen", help="write a seeded torque profile CSV for an arm")
    g.add_argument("--arm", required=True, help="arm TOML (scenarios/arms/*.toml)")
    g.add_argument("--out", required=True, help="TAU.csv to write")
    g.add_argument("--seed", type=int, default=1)
    g.add_argument("--duration", type=float, default=2.0, help="s (default 2)")
    g.add_argument("--rate", type=float, default=1000.0, help="rows per second (default 1000)")
    g.set_defaults(func=cmd_gen)

    c = sub.add_parser("check", help="compare a replay TRAJ.csv with MuJoCo")
    c.add_argument("--arm", required=True)
    c.add_argument("--torques", required=True, help="TAU.csv given to the replay")
    c.add_argument("--x0", required=True, help="Q1,Q2,DQ1,DQ2 given to the replay")
    c.add_argument("--traj", required=True, help="TRAJ.csv written by the replay")
    c.add_argument("--tol", type=float, default=1e-6, help="rad (default 1e-6)")
    c.add_argument("--timestep", type=float, default=1e-4, help="MuJoCo step, must divide the rows (default 1e-4 s)")
    c.set_defaults(func=cmd_check)

    s = sub.add_parser("self-test", help="numpy RK4 vs MuJoCo, no armloop binary needed")
    s.add_argument("--arm", required=True)
    s.add_argument("--torques", help="TAU.csv (default: the gen profile for this arm, --seed)")
    s.add_argument("--seed", type=int, default=1)
    s.add_argument("--x0", default="0.3,0.9,0.5,-0.5", help="Q1,Q2,DQ1,DQ2 (default 0.3,0.9,0.5,-0.5)")
    s.add_argument("--tol", type=float, default=1e-6)
    s.add_argument("--timestep", type=float, default=1e-4)
    s.set_defaults(func=cmd_self_test)

    args = p.parse_args(argv)
    try:
        return args.func(args)
    except InputError as e:
        print(f"replay_vs_mujoco.py: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
