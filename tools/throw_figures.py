"""Re-measure docs/throw.md's release and compliance figures on the current default design (issue 11).

Each section runs the command docs/throw.md states for its table, seeded, so the figures do not
depend on the machine's load::

    PYTHONPATH=src python tools/throw_figures.py                 # the docs' counts (400 throws a cell)
    PYTHONPATH=src python tools/throw_figures.py --quick         # 100 throws a cell
    PYTHONPATH=src python tools/throw_figures.py --only triggers

Sections (``--only``, repeatable):

``triggers``
    Closed-loop Monte Carlo per trigger at 80/90/100 mph, zone 5, typical batter, rigid plant:
    ``plate_scatter(plan, trigger=..., n, seed=0)`` (:mod:`pitchbot.analysis.release_budget`) with the
    design's mechanism, the uncertainty file's robot part; the jitter-free scatter and the jitter
    budget for 0.5 in from ``jitter_budget(plan, 0.5, trigger=..., n, seed=0)`` (its σ_other is the
    same Monte Carlo with ``with_jitter(0.0)``), |d| in in/ms; the same with ``Uncertainty.default()``
    (ball and air too); and the predicting trigger with the ideal switch.
``mechanisms``
    The same Monte Carlo with each catalogue mechanism (``CATALOGUE[name]``): time and predict at
    each speed, and the position trigger at 100 mph (the spring catch only position-triggered).
``elastic``
    Single throws, zone 5, default imperfections (``throw(plan, plant=PlantConfig(compliance=True,
    backlash=...), controller=ControllerConfig(notch_q=...))`` on the plan of ``Arm.default()``, and the
    shipped compliant controller on the plan of the design with ``enabled = true``): the miss against
    the rigid throw [in], the elastic tip velocity |J(q)(q̇ − θ̇)| at separation [m/s] and the longest
    current-limit saturation [ms].
``modes``
    The linearised modes at the design's ``release_q`` (gravity off): the generalised eigenvalues of
    M = diag(B_l, J_m), K = [[K, −K], [−K, K]] with the gearboxes alone and with the links' modes, and
    with the motors held (B_l, K alone); each link alone √(k/J_l).
``controller``
    The robot alone (``throw_batch(plan, n, rng=1, controller=..., release=...)``, 2000 throws, 500 with
    ``--quick``) with the compliant controller's parts switched one at a time.
``release``
    The separation at each speed (``release_plan(plan, ReleaseConfig())``: F_need = m_b|a − g|, the
    fingers' push Δv and its spin bound, :func:`pitchbot.arm.release.separation_residual`), and how far
    the aimed trigger moves the fire time (``aim_release`` with ``aim="plan"`` minus the default).
``compliant_mc``
    ``pitchbot montecarlo --speed mph --target 5 --engine closed_loop --n 2000`` (500 with ``--quick``) on the
    rigid design and on the design with ``enabled = true`` (the docs' ``compliant.toml``).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from pitchbot.analysis.release_budget import jitter_budget, plate_scatter
from pitchbot.analysis.uncertainty import Uncertainty
from pitchbot.arm import dynamics as dyn
from pitchbot.arm.compliance import natural_frequency
from pitchbot.arm.design import Arm
from pitchbot.arm.release import CATALOGUE
from pitchbot.field.batter import Batter
from pitchbot.planning.planner import Plan, plan
from pitchbot.throwing import throw as th
from pitchbot.units import FT, IN

SPEEDS = (80.0, 90.0, 100.0)
TRIGGERS = ("time", "position", "predict")
SECTIONS = ("triggers", "mechanisms", "elastic", "modes", "controller", "compliant_mc", "release")


def enabled(arm: Arm) -> Arm:
    """``arm`` with its ``[compliance]`` switched on (the docs' ``compliant.toml``)."""
    return arm.with_compliance(enabled=True)


def plans(arm: Arm) -> dict[float, Plan]:
    """The zone-5 plan at each speed for the typical batter."""
    return {mph: plan(arm, batter=Batter.default(), target=5, speed_mph=mph) for mph in SPEEDS}


def triggers(n: int) -> None:
    """The scatter per trigger, the jitter budget and the ball-and-air column."""
    print(f"\n## triggers (rigid plant, zone 5, {n} throws a cell, seed 0)")
    print("| mph | trigger | sigma design's mech | bias_z | bias_x | sigma no jitter | budget 0.5 in [us] | |d| [in/ms] "
          "| ball and air too |")
    for mph, p in plans(Arm.default()).items():
        for trig in TRIGGERS:
            r = plate_scatter(p, trigger=trig, n=n, seed=0)
            b = jitter_budget(p, 0.5, trigger=trig, n=n, seed=0)
            full = plate_scatter(p, trigger=trig, n=n, seed=0, uncertainty=Uncertainty.default())
            print(f"| {mph:.0f} | {trig} | {r['sigma_in']:.2f} | {r['bias_z_in']:+.2f} | {r['bias_x_in']:+.2f} "
                  f"| {b.sigma_other_in:.2f} | {b.jitter * 1e6:.0f} | {b.timing_in_per_ms:.1f} "
                  f"| {full['sigma_in']:.2f} |", flush=True)
        ideal = plate_scatter(p, mechanism=CATALOGUE["ideal"], trigger="predict", n=n, seed=0)
        print(f"| {mph:.0f} | predict, ideal switch | {ideal['sigma_in']:.2f} | {ideal['bias_z_in']:+.2f} | | | | | |",
              flush=True)


def mechanisms(n: int) -> None:
    """The scatter each catalogue mechanism gives."""
    print(f"\n## mechanisms (rigid plant, zone 5, {n} throws a cell, seed 0): sigma [in]")
    names = ("pneumatic_finger", "solenoid_latch", "electromagnet", "spring_catch", "ideal")
    print("| mph | trigger | " + " | ".join(names) + " |")
    for mph, p in plans(Arm.default()).items():
        trigs = ("time", "predict") + (("position",) if mph == 100.0 else ())
        for trig in trigs:
            cells = []
            for name in names:
                if name == "spring_catch" and trig != "position":
                    cells.append("—")  # cam-tripped: position only
                    continue
                cells.append(f"{plate_scatter(p, mechanism=CATALOGUE[name], trigger=trig, n=n, seed=0)['sigma_in']:.2f}")
            print(f"| {mph:.0f} | {trig} | " + " | ".join(cells) + " |", flush=True)


def _single(p: Plan, **kw: object) -> tuple[float, float, float, float, float]:
    r = th.throw(p, **kw)  # type: ignore[arg-type]
    s = r.summary()
    assert r.separation is not None
    return (s["plate_x_error_in"], s["plate_z_error_in"], float(np.linalg.norm(r.separation.elastic_velocity)),
            max(s["saturation_ms"]), s["plate_z"])


def elastic() -> None:
    """The compliant single throws: miss against the rigid throw, elastic tip velocity, saturation."""
    print("\n## elastic (single throws, zone 5, default imperfections): miss vs rigid [in], |v_el| [m/s], sat [ms]")
    rigid_plans, on_plans = plans(Arm.default()), plans(enabled(Arm.default()))
    C, P = th.ControllerConfig, th.PlantConfig
    cases = {
        "compliant, rigid design's controller": (False, {"plant": P(compliance=True)}),
        "compliant, gearboxes alone, rigid design's controller": (False, {"plant": P(compliance=True, link_modes=False)}),
        "compliant, notch 0.7": (False, {"plant": P(compliance=True), "controller": C(notch_q=0.7)}),
        "compliant, no backlash, notch 0.7": (False, {"plant": P(compliance=True, backlash=False),
                                                      "controller": C(notch_q=0.7)}),
        "compliant, gearboxes alone, notch 0.7": (False, {"plant": P(compliance=True, link_modes=False),
                                                          "controller": C(notch_q=0.7)}),
        "compliant, gearboxes alone, no backlash, notch 0.7": (False, {"plant": P(compliance=True, link_modes=False,
                                                                                    backlash=False),
                                                                       "controller": C(notch_q=0.7)}),
        "rigid, notch 0.7": (False, {"controller": C(notch_q=0.7)}),
        "shipped compliant controller (enabled design)": (True, {}),
        "shipped compliant controller, no backlash": (True, {"plant": P(backlash=False)}),
        "shipped compliant controller, plant gearboxes alone": (True, {"plant": P(link_modes=False)}),
    }
    for mph in SPEEDS:
        x0, z0, *_ = _single(rigid_plans[mph])
        print(f"| {mph:.0f} | rigid, default | miss {math.hypot(x0, z0):.2f} in against the plan |", flush=True)
        for label, (on, kw) in cases.items():
            p = on_plans[mph] if on else rigid_plans[mph]
            try:
                x, z, v, sat, _ = _single(p, **kw)
            except Exception as e:  # a lost throw is a finding, not a crash of the table
                print(f"| {mph:.0f} | {label} | lost: {type(e).__name__}: {e} |", flush=True)
                continue
            print(f"| {mph:.0f} | {label} | {math.hypot(x - x0, z - z0):.1f} in | {v:.2f} m/s | {sat:.1f} ms "
                  f"| (vs plan {z:+.2f} z) |", flush=True)
    # the compliant plant's RK4 step: the shipped compliant throw at 1 / 2 / 4 steps per period
    heights = [_single(on_plans[100.0], plant=P(substeps=k))[4] * 12.0 for k in (1, 2, 4)]
    print("100 mph shipped compliant throw, plate height at 1 / 2 / 4 RK4 steps a period: "
          + " / ".join(f"{h:.3f}" for h in heights) + " in", flush=True)


def modes() -> None:
    """The linearised mode frequencies at the release pose [Hz] (the mass matrix does not depend on gravity)."""
    print("\n## modes (release_q, gravity off) [Hz]")
    arm = Arm.default()
    c = arm.compliance
    assert c is not None
    nominal = arm.params(with_ball=True)
    b_l = dyn.mass_matrix(th.link_model(nominal), np.asarray(arm.release_q, dtype=float))
    j_m = np.asarray(nominal.gear_ratio ** 2 * nominal.rotor_inertia, dtype=float)
    for lm in (False, True):
        k = np.diag(c.joint_stiffness(lm))
        m = np.block([[b_l, np.zeros((3, 3))], [np.zeros((3, 3)), np.diag(j_m)]])
        w2 = np.sort(np.linalg.eigvals(np.linalg.solve(m, np.block([[k, -k], [-k, k]]))).real)[3:]
        held = np.sort(np.linalg.eigvals(np.linalg.solve(b_l[1:, 1:], k[1:, 1:])).real)
        alone = np.sqrt(np.diag(k)[1:] / np.diag(b_l)[1:])
        f = lambda w: ", ".join(f"{x / (2 * math.pi):.1f}" for x in np.sqrt(np.maximum(w, 0.0)))  # noqa: E731
        print(f"link_modes={lm}: coupled {f(w2)}; motors held (links 2, 3) {f(held)}; each link alone "
              f"{', '.join(f'{x / (2 * math.pi):.1f}' for x in alone)}; k {np.diag(k).tolist()}; J_m {j_m.tolist()}; "
              f"J_l {np.diag(b_l).tolist()}", flush=True)
    # the crossover cap's inputs on the shipped (enabled) design: each joint's two-inertia mode on the
    # controller's spring (gearbox_inertias), the motor-alone crossover 2ζf_n(1 + J_l/J_m) at 20 Hz, and
    # the capped bandwidths
    on = enabled(arm)
    k_c, jm_c, jl_c = th.gearbox_inertias(on)
    f0 = natural_frequency(k_c, jm_c, jl_c) / (2 * math.pi)
    cfg = th.ControllerConfig(crossover_cap=1.0)
    fc = 2.0 * cfg.damping * cfg.bandwidth_hz * (1.0 + jl_c / jm_c)
    print(f"controller's two-inertia modes {', '.join(f'{x:.0f}' for x in f0)} Hz; motor-alone crossover at "
          f"{cfg.bandwidth_hz:.0f} Hz {', '.join(f'{x:.0f}' for x in fc)} Hz; capped bandwidths "
          f"{', '.join(f'{x:.1f}' for x in th.joint_bandwidths(on, cfg))} Hz", flush=True)


def _batch_row(p: Plan, n: int, **kw: object) -> str:
    b = th.throw_batch(p, n, rng=1, **kw)  # type: ignore[arg-type]
    s = b.summary()
    dx = (b.plate_x - b.plan_summary["plate_x"] * FT) / IN
    dz = (b.plate_z - b.plan_summary["plate_z"] * FT) / IN
    return (f"{s['plate_z_error_in_mean']:+.2f} | {math.hypot(s['plate_x_error_in_std'], s['plate_z_error_in_std']):.2f} "
            f"| {float(np.nanmean(np.hypot(dx, dz))):.2f} | {float(np.max(b.saturation_time)) * 1e3:.1f} "
            f"| σ_z {s['plate_z_error_in_std']:.2f}, strike {s['strike_rate']:.3f}")


def controller(n: int) -> None:
    """The robot alone with the compliant controller's parts switched one by one (``throw_batch(plan, n,
    rng=1, controller=..., release=...)``; the compliant rows on the design with ``enabled = true``)."""
    print(f"\n## controller (robot alone, zone 5, {n} throws, rng=1): bias_z | sigma radial | mean radial miss "
          "| longest saturation [ms] | ...")
    C, R = th.ControllerConfig, th.ReleaseConfig
    rows = {
        "rigid plant, C(), R()": (False, {}),
        "notch 0.7: C(notch_q=0.7, windup=False, crossover_cap=None), R(aim='plan')":
            (True, {"controller": C(notch_q=0.7, windup=False, crossover_cap=None), "release": R(aim="plan")}),
        "notch 0.3: C(notch_q=0.3, windup=False, crossover_cap=None), R(aim='plan')":
            (True, {"controller": C(notch_q=0.3, windup=False, crossover_cap=None), "release": R(aim="plan")}),
        "notch 0.3, cap: C(notch_q=0.3, windup=False), R(aim='plan')":
            (True, {"controller": C(notch_q=0.3, windup=False), "release": R(aim="plan")}),
        "notch 0.3, cap, wind-up: C(notch_q=0.3), R(aim='plan')":
            (True, {"controller": C(notch_q=0.3), "release": R(aim="plan")}),
        "notch 0.3, cap, aim: C(notch_q=0.3, windup=False), R()": (True, {"controller": C(notch_q=0.3, windup=False)}),
        "notch 0.3, cap, wind-up, aim (the previous default): C(notch_q=0.3), R()": (True, {"controller": C(notch_q=0.3)}),
        "notch 0.7, cap: C(windup=False), R(aim='plan')": (True, {"controller": C(windup=False), "release": R(aim="plan")}),
        "notch 0.7, cap, wind-up: C(), R(aim='plan')": (True, {"release": R(aim="plan")}),
        "notch 0.7, cap, aim: C(windup=False), R()": (True, {"controller": C(windup=False)}),
        "default (the design's notch 0.7, cap, wind-up, aim): C(), R()": (True, {}),
    }
    rigid_plans, on_plans = plans(Arm.default()), plans(enabled(Arm.default()))
    for mph in SPEEDS:
        for label, (on, kw) in rows.items():
            p = on_plans[mph] if on else rigid_plans[mph]
            try:
                row = _batch_row(p, n, **kw)
            except Exception as e:  # the aimed trigger's nominal throw can land short: a lost loop, reported
                row = f"lost: {type(e).__name__}: {e}"
            print(f"| {mph:.0f} | {label} | {row} |", flush=True)


def compliant_mc(n: int) -> None:
    """``pitchbot montecarlo --speed mph --target 5 --engine closed_loop --n n`` (seed 0, the shipped
    uncertainty file) on the rigid design and with ``--design compliant.toml`` (``enabled = true``)."""
    from pitchbot.analysis.montecarlo import run_monte_carlo

    print(f"\n## compliant_mc (closed-loop Monte Carlo, zone 5, {n} pitches, seed 0): σ_x, σ_z (σ_plate), bias_z, strike")
    for label, arm in (("rigid", Arm.default()), ("compliant", enabled(Arm.default()))):
        for mph, p in plans(arm).items():
            s = run_monte_carlo(p, Uncertainty.default(), n, seed=0, engine="closed_loop", batter=p.batter,
                                ball=p.ball, env=p.env).summary()
            print(f"| {mph:.0f} | {label} | {s['sigma_x_in']:.2f}, {s['sigma_z_in']:.2f} "
                  f"({math.hypot(s['sigma_x_in'], s['sigma_z_in']):.2f}) | {s['plate_z_bias_in']:+.2f} "
                  f"| {s['strike_probability']:.3f} |", flush=True)


def release() -> None:
    """The separation's figures (force needed, the fingers' push Δv and its spin bound) on the rigid
    plans, and the aimed trigger's shift of the fire time on the enabled design's plans."""
    from pitchbot.arm import release as rel

    print("\n## release (zone 5): F_need [N], |a - g| [g], dv [cm/s], dw bound [rad/s]; aim shift [us]")
    rigid_plans, on_plans = plans(Arm.default()), plans(enabled(Arm.default()))
    for mph in SPEEDS:
        p = rigid_plans[mph]
        rp = th.release_plan(p, th.ReleaseConfig())
        m = p.arm.payload.ball_mass
        dv, dw = rel.separation_residual(rp.mechanism, np.array(rp.force_needed), m, p.ball.radius)
        shift = (th.aim_release(on_plans[mph], release=th.ReleaseConfig(aim="plan")).compensate
                 - th.aim_release(on_plans[mph]).compensate)
        print(f"| {mph:.0f} | {rp.force_needed:.0f} N | {rp.force_needed / m / 9.80665:.0f} g | {float(dv) * 100:.1f} cm/s "
              f"| {float(dw):.1f} rad/s | aim moves the fire time {shift * 1e6:+.0f} us |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 throws a Monte Carlo cell instead of 400")
    ap.add_argument("--only", action="append", choices=SECTIONS, help="run only this section (repeatable)")
    ap.add_argument("--n", type=int, default=None, help="throws a Monte Carlo cell (overrides --quick)")
    a = ap.parse_args()
    n = a.n if a.n is not None else (100 if a.quick else 400)
    if n < 10:
        raise SystemExit(f"--n must be at least 10 throws for a scatter, got {n}")
    for s in a.only or SECTIONS:
        if s == "triggers":
            triggers(n)
        elif s == "mechanisms":
            mechanisms(n)
        elif s == "elastic":
            elastic()
        elif s == "release":
            release()
        elif s == "controller":
            controller(500 if a.quick else 2000 if a.n is None else a.n)
        elif s == "compliant_mc":
            compliant_mc(500 if a.quick else 2000 if a.n is None else a.n)
        else:
            modes()


if __name__ == "__main__":
    main()
