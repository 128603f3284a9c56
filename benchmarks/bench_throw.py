"""One closed-loop throw in pitchbot against the same throw stepped in MuJoCo from Python; batched throws/s.

Both single throws use the same controller (computed torque with the nominal model, 2 kHz, one
sample of delay), exact sensors, an ideal current loop, the default RK4 step (one per control
period) and the same plan. Like with like: the MuJoCo loop
(:func:`pitchbot.throwing.mujoco_check.closed_loop`, ``mj_step`` from Python) calls the same raw
compiled inverse-dynamics kernel for its controller that pitchbot's compiled loop calls, not the
slower checked single-state API. Timed, alternating in each round (median): the whole
:func:`pitchbot.throwing.throw.throw`, its compiled loop alone (:func:`pitchbot.throwing.sim.simulate`)
the MuJoCo loop, and the throw's ball flight alone on ``throw()``'s compiled RK4 and on the DOP853
reference. The first ``throw()`` (JIT or cache load) is timed apart. Then
:func:`pitchbot.throwing.throw.throw_batch` gives throws per second with the default
imperfections, with every imperfection on (sensor noise of one encoder count added), and with the
compliant drive train on (the design with its [compliance] enabled: gearbox stiffness, damping and
backlash, the tubes' bending modes, and the controller the design sets for them; default
imperfections; issue 11's target is 1,000 throws/s).

    python benchmarks/bench_throw.py           # 10 rounds, 10 000 + 2 000 + 10 000 batched throws
    python benchmarks/bench_throw.py --quick   # 3 rounds, 1 000 + 200 + 1 000
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np
from common import TARGETS, Row, alternate, first_call, report

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from pitchbot.arm import closed_form as cf
from pitchbot.arm import dynamics as dyn
from pitchbot.arm.design import Arm
from pitchbot.ball.flight import fly
from pitchbot.field.batter import Batter
from pitchbot.planning.planner import plan
from pitchbot.throwing import mujoco_check as mjcf
from pitchbot.throwing import sim
from pitchbot.throwing import throw as th


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rounds and throws")
    args = ap.parse_args(argv)
    n_rounds, n, n_noisy = (3, 1000, 200) if args.quick else (10, 10_000, 2000)

    p = plan(Arm.default(), batter=Batter.default(), target="middle", speed_mph=90.0)
    cfg = {"controller": th.ControllerConfig(), "sensors": th.SensorConfig.perfect(),
           "release": th.ReleaseConfig.perfect(), "plant": th.PlantConfig.perfect(coulomb=False)}
    results = []
    jit = first_call(lambda: results.append(th.throw(p, **cfg)))  # compiles (or loads) the kernels
    result = results[0]
    arm = result.arm
    ctrl = th.control_law(arm, cfg["controller"])
    ref = th.reference_trajectory(arm, p, ctrl.period, cfg["plant"].settle)
    drive = th.plant_drive(arm, cfg["plant"], th.plant_factors(cfg["plant"], 1, None))
    sens = th.sensor_model(arm, cfg["sensors"], ctrl.period)
    ts = np.array([result.release.t])
    rel = result.release

    def kernel_torque(model, q, dq, ddq):  # type: ignore[no-untyped-def]
        return cf.inverse_dynamics_one(model.lumped, q, dq, ddq, model.viscous, model.coulomb)

    torque = kernel_torque if dyn.HAVE_NUMBA else None
    # throw() caches per-plan work (the reference, the release plan and its 12 flights: th.per_plan); a
    # plan not thrown before pays it: a fresh copy of the plan each round
    fresh = iter([copy.deepcopy(p) for _ in range(n_rounds)])
    contenders = {
        "throw": lambda: th.throw(p, **cfg),
        "throw_new_plan": lambda: th.throw(next(fresh), **cfg),
        "loop": lambda: sim.simulate(drive, ctrl, sens, ref, ref.q[:1], ref.dq[:1], ts,
                                     substeps=cfg["plant"].substeps, dq_limit=arm.dq_max),
        "mujoco": lambda: mjcf.closed_loop(result, torque=torque),
        # the throw's flight alone: the compiled RK4 throw() flies it on, and the DOP853 reference
        "flight": lambda: fly(rel.position, rel.velocity, rel.spin, ball=result.ball, env=result.env, method="rk4"),
        "flight_dop853": lambda: fly(rel.position, rel.velocity, rel.spin, ball=result.ball, env=result.env)}
    contenders["mujoco"]()
    t = alternate(contenders, n_rounds)
    q_mj, _ = mjcf.closed_loop(result, torque=torque)
    dq_max = float(np.max(np.abs(q_mj - result.q)))
    print(f"one closed-loop throw, {len(ref.q)} control samples at {1 / ctrl.period:.0f} Hz, "
          f"{cfg['plant'].substeps} RK4 step(s) each; median of {n_rounds} alternated rounds:")
    print(f"  pitchbot throw() total   {t['throw'] * 1e3:8.2f} ms  (a plan thrown before: loop, flight, contacts)")
    print(f"  pitchbot throw(), new plan {t['throw_new_plan'] * 1e3:6.2f} ms  (its first throw: per-plan work not cached)")
    print(f"  pitchbot compiled loop   {t['loop'] * 1e3:8.2f} ms")
    print(f"  MuJoCo from Python       {t['mujoco'] * 1e3:8.2f} ms  (controller: "
          f"{'raw compiled kernel' if torque else 'dynamics.inverse_dynamics'})")
    print(f"  its flight: compiled RK4 {t['flight'] * 1e3:.2f} ms, DOP853 {t['flight_dop853'] * 1e3:.2f} ms")
    print(f"  max |q_MuJoCo − q_pitchbot| over the throw: {dq_max:.2e} rad (MuJoCo: armature only, no Coulomb)")

    th.throw_batch(p, 64)  # warm-up
    t0 = time.perf_counter()
    b = th.throw_batch(p, n, rng=1)
    rate = n / (time.perf_counter() - t0)
    noisy = th.SensorConfig(noise_counts=1.0)
    th.throw_batch(p, 16, sensors=noisy)
    t0 = time.perf_counter()
    th.throw_batch(p, n_noisy, rng=1, sensors=noisy)
    rate_noisy = n_noisy / (time.perf_counter() - t0)
    s = b.summary()
    print(f"batched, default imperfections: {rate:,.0f} throws/s; strike rate {s['strike_rate']:.3f}, "
          f"plate_z σ {s['plate_z_error_in_std']:.2f} in; with sensor noise too: {rate_noisy:,.0f} throws/s")
    # the design with its [compliance] enabled, as a user switches it on: the gearboxes, the tubes' bending
    # modes and the controller the design sets for them (crossover cap, wind-up, notch, aimed trigger)
    arm = Arm.default()
    assert arm.compliance is not None
    flexible = arm.with_compliance(enabled=True)
    pf = plan(flexible, batter=Batter.default(), target="middle", speed_mph=90.0)
    th.throw_batch(pf, 64)  # warm-up
    t0 = time.perf_counter()
    bc = th.throw_batch(pf, n, rng=1)
    rate_flex = n / (time.perf_counter() - t0)
    sc = bc.summary()
    print(f"batched, compliant drive train (the design's, enabled): {rate_flex:,.0f} throws/s; "
          f"plate_z σ {sc['plate_z_error_in_std']:.2f} in")

    rows = [Row("throw", "ms", t["throw"] * 1e3, target=TARGETS["throw"], met=t["throw"] < 5e-3,
                note="whole throw() of a plan thrown before: compiled loop, flight, contacts"),
            Row("throw_new_plan", "ms", t["throw_new_plan"] * 1e3,
                note="first throw() of a plan: the per-plan reference and release plan computed, not cached"),
            Row("throw_vs_mujoco", "ms", t["throw"] * 1e3, t["mujoco"] * 1e3, t["mujoco"] / t["throw"],
                TARGETS["throw_vs_mujoco"], t["throw"] < t["mujoco"], "whole throw() against the MuJoCo loop"),
            Row("throw_loop_vs_mujoco", "ms", t["loop"] * 1e3, t["mujoco"] * 1e3, t["mujoco"] / t["loop"],
                note="pitchbot's compiled loop alone against the MuJoCo loop (same controller kernel)"),
            Row("throw_flight", "ms", t["flight"] * 1e3, t["flight_dop853"] * 1e3, t["flight_dop853"] / t["flight"],
                note="the throw's flight: compiled RK4 + quintic Hermite (throw()'s, 2 ms step) against DOP853 rtol 1e-10"),
            Row("throw_batch", "throws/s", rate_noisy, target=TARGETS["throw_batch"], met=rate_noisy >= 1e4,
                note=f"every imperfection incl. sensor noise 1 count, {n_noisy} throws"),
            Row("throw_batch_default", "throws/s", rate, note=f"default imperfections (no sensor noise), {n} throws"),
            Row("throw_batch_compliant", "throws/s", rate_flex, target=TARGETS["throw_batch_compliant"],
                met=rate_flex >= 1e3, note=f"the design's compliant drive train and controller, default imperfections, {n} throws"),
            Row("throw_first_call", "s", jit, note="first throw() incl. numba JIT or cache load")]
    report("throw", "closed-loop throw", rows, quick=args.quick)


if __name__ == "__main__":
    main()
