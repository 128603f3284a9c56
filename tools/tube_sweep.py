"""How stiff the links' tubes must be for the compliant controller to hold the throw (issue 11).

With the links' first bending modes on (``PlantConfig(compliance=True, link_modes=True)``: each tube's
root hinge k_h = 3EI/L in series with its gearbox, :mod:`pitchbot.arm.compliance`) the shipped
controller loses the 100 mph pitch to zone 5 (docs/throw.md). This script measures, with the same
closed-loop batch (``throw_batch(plan, n, rng=1, plant=PlantConfig(compliance=True, link_modes=True))``
on a plan of the design with ``[compliance] enabled = true``), where it holds as the tubes stiffen::

    PYTHONPATH=src python tools/tube_sweep.py --quick      # 300 throws a point (about 4 min on 2 loaded cores)
    PYTHONPATH=src python tools/tube_sweep.py              # 1000 throws a point

Three tables (``--only``):

``hinge``
    Both tubes' hinge stiffness × a factor (1 = the design's tubes, ∞ = gearboxes alone; the modulus
    scaled, the link masses unchanged): the stiffness the loop needs, whatever tube gives it. Each
    factor with two controllers: the shipped one (wind-up feed-forward, crossover cap, notch and the
    aimed trigger's nominal model on the gearbox stiffness k_g: the plan's design says
    ``link_modes = false`` and only the plant bends), and the same controller on the series joint
    k_s = k_g·k_h/(k_g + k_h) (the plan's design says ``link_modes = true``:
    :func:`pitchbot.throwing.throw.gearbox_inertias` and ``windup_stiffness`` then give k_s).

``tubes``
    Named tubes (wall, modulus), each with its mass: tube mass m = ρ·π/4·(D² − (D − 2t)²)·L at
    ρ = 1.6 g/cm³; the design's link masses (2.5 and 1.2 kg) already carry its current tubes'
    0.48 and 0.26 kg (the design file's comments), and a tube heavier than that adds the excess to
    the link (a uniform rod over the link's length: at −L/2, transverse inertia Δm·L²/12), the plan
    re-planned on the heavier arm.

``final``
    The conclusion's points at 1000 throws (whatever ``--quick`` says): the gearboxes alone, and the
    design's tubes and the M55 tubes at the design's walls with the series controller (the M55 tube
    also on the link masses as designed, the point tests/test_compliance_tubes.py asserts).

Sources: ρ and the moduli, A Composites, Inc., "Mechanical Properties of Carbon Fiber Composite
Materials, Fiber / Epoxy resin (120 °C cure)", product specification reference sheet: unidirectional,
Vf = 60 %, E₁ = 135 GPa (standard-modulus fibre), 175 GPa (high-modulus), 300 GPa (M55 ultra-high
modulus); density 1.6 g/cm³. A pure 0° tube is an upper bound on a real tube's bending modulus (a
tube needs off-axis plies for torsion and handling); the design's 127 GPa is the Goodwinds pultruded
figure (design file).
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from pitchbot.arm.compliance import Tube, hinge_stiffness
from pitchbot.arm.design import Arm, Link, combine_bodies
from pitchbot.ball.flight import FlightError
from pitchbot.field.batter import Batter
from pitchbot.planning.planner import Plan, plan
from pitchbot.throwing import throw as th

#: Carbon/epoxy density [kg/m³] (A Composites sheet, module docstring).
DENSITY = 1600.0
#: The tube mass each link's mass already carries [kg] (default_arm.toml, [compliance.link.N] comments).
ALLOWANCE = {2: 0.48, 3: 0.26}
#: Moduli [Pa] (module docstring): the design's pultruded figure and the sheet's unidirectional ones.
MODULI = {"design 127": 1.27e11, "std UD 135": 1.35e11, "HM UD 175": 1.75e11, "M55 UD 300": 3.0e11}
FACTORS = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, math.inf)  # 6: the design's modulus × 6 stays under the file's 1e12 Pa
#: Named tubes: (label, link 2 wall [m], link 3 wall [m], modulus key).
TUBES = (
    ("design", 0.002, 0.0015, "design 127"),
    ("walls x2", 0.004, 0.003, "design 127"),
    ("walls x4", 0.008, 0.006, "design 127"),
    ("M55, design walls", 0.002, 0.0015, "M55 UD 300"),
    ("M55, walls x1.5", 0.003, 0.00225, "M55 UD 300"),
    ("M55, walls x2", 0.004, 0.003, "M55 UD 300"),
)
HOLD_SIGMA_IN = 0.2  # σ_z within this of the gearbox-only figure, and every throw a strike: the loop holds


def tube_mass(tube: Tube, length: float, density: float = DENSITY) -> float:
    """ρ·π/4·(D² − (D − 2t)²)·L [kg]."""
    d_in = tube.outer_diameter - 2.0 * tube.wall
    return density * math.pi / 4.0 * (tube.outer_diameter ** 2 - d_in ** 2) * length


def with_tubes(arm: Arm, walls: dict[int, float], modulus: float, *, add_mass: bool = True) -> tuple[Arm, dict[int, float]]:
    """``arm`` with links 2 and 3's tubes of the given walls [m] and modulus [Pa] (their hinges
    recomputed), each link's mass raised by its tube's excess over :data:`ALLOWANCE` when ``add_mass``.
    Returns the arm and each tube's mass [kg]."""
    c = arm.compliance
    assert c is not None and c.tubes[1] is not None and c.tubes[2] is not None
    lengths = {2: float(arm.params().a2), 3: float(arm.params().a3)}
    tubes = list(c.tubes)
    hinge = list(c.hinge)
    links = list(arm.links)
    masses = {}
    for j in (2, 3):
        old = c.tubes[j - 1]
        assert old is not None
        t = dataclasses.replace(old, wall=walls[j], modulus=modulus)
        tubes[j - 1], hinge[j - 1] = t, hinge_stiffness(t, lengths[j])
        masses[j] = tube_mass(t, lengths[j])
        extra = masses[j] - ALLOWANCE[j]
        if add_mass and extra > 0:
            lk = links[j - 1]
            L = lengths[j]
            m, com, inertia = combine_bodies([lk.mass, extra], [lk.com, [-L / 2.0, 0.0, 0.0]],
                                             [np.diag(lk.inertia), np.diag([0.0, extra * L * L / 12.0, extra * L * L / 12.0])])
            links[j - 1] = Link(mass=m, com=tuple(float(x) for x in com),  # type: ignore[arg-type]
                                inertia=tuple(float(x) for x in np.diag(inertia)))  # type: ignore[arg-type]
    comp = dataclasses.replace(c, tubes=tuple(tubes), hinge=tuple(hinge), link_modes=True)  # type: ignore[arg-type]
    return dataclasses.replace(arm, compliance=comp, links=tuple(links)), masses  # type: ignore[arg-type]


def scale_hinges(arm: Arm, factor: float) -> Arm:
    """``arm`` with both tubes' hinge stiffness k_h = 3EI/L × ``factor`` (the modulus scaled, so the
    design file can say it; the masses unchanged), or without the links' modes (``factor`` ∞)."""
    c = arm.compliance
    assert c is not None
    if not math.isfinite(factor):
        return arm.with_compliance(link_modes=False)
    tubes = tuple(None if t is None else dataclasses.replace(t, modulus=t.modulus * factor) for t in c.tubes)
    hinge = tuple(h * factor for h in c.hinge)
    comp = dataclasses.replace(c, tubes=tubes, hinge=hinge, link_modes=True)  # type: ignore[arg-type]
    return dataclasses.replace(arm, compliance=comp)


def measure(p: Plan, arm: Arm, n: int, *, series: bool = False) -> dict[str, float]:
    """The closed-loop batch ``throw_batch(plan, n, rng=1, plant=PlantConfig(compliance=True,
    link_modes=...))`` on ``arm``'s tubes (their modes on unless ``arm``'s ``link_modes`` is off: the
    gearboxes alone), ``p`` planned for ``arm``'s masses and carrying ``arm`` as its design with
    ``link_modes = series``: the controller's k is the design's joint stiffness
    (:func:`pitchbot.throwing.throw.gearbox_inertias`), so ``series`` sets the wind-up, cap, notch and the
    aimed trigger's nominal model on the series joint, and without it on the gearbox alone (the
    shipped design's controller). Returns the height miss's mean and σ [in] and the strike rate (NaN,
    NaN, 0 when the aimed trigger's nominal throw never reaches the plate)."""
    c = arm.compliance
    assert c is not None
    ctrl_arm = dataclasses.replace(arm, compliance=dataclasses.replace(c, link_modes=series))
    ctrl_plan = dataclasses.replace(p, design_toml=ctrl_arm.to_toml())
    try:
        s = th.throw_batch(ctrl_plan, n, rng=1, plant=th.PlantConfig(compliance=True, link_modes=c.link_modes)).summary()
    except FlightError:  # the aimed trigger's nominal throw itself lands short: the loop is lost
        return {"mean": math.nan, "std": math.nan, "strike": 0.0}
    return {"mean": float(s["plate_z_error_in_mean"]), "std": float(s["plate_z_error_in_std"]),
            "strike": float(s["strike_rate"])}


def compliant_design() -> Arm:
    return Arm.default().with_compliance(enabled=True)


def pitch(arm: Arm) -> Plan:
    return plan(arm, batter=Batter.default(), target=5, speed_mph=100.0)


def holds(r: dict[str, float], ref: dict[str, float]) -> bool:
    return r["strike"] == 1.0 and abs(r["std"] - ref["std"]) <= HOLD_SIGMA_IN


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="300 throws a point instead of 1000")
    ap.add_argument("--only", default="hinge,tubes", help="tables: hinge, tubes, final (comma separated)")
    args = ap.parse_args()
    n = 300 if args.quick else 1000
    only = set(args.only.split(","))
    if not only <= {"hinge", "tubes", "final"}:
        ap.error(f"--only takes hinge, tubes and final, got {args.only!r}")
    arm = compliant_design()
    base = pitch(arm)
    ref = measure(base, scale_hinges(arm, math.inf), n)
    print(f"# 100 mph zone 5, throw_batch n={n} rng=1; gearboxes alone: mean {ref['mean']:+.2f} in, "
          f"sigma_z {ref['std']:.2f} in, strike {ref['strike']:.3f}; holds = strike 1.0 and sigma_z within "
          f"{HOLD_SIGMA_IN} in of it")
    if "hinge" in only:
        c = arm.compliance
        assert c is not None
        print("\n| hinge factor | k_s2, k_s3 [kN·m/rad] | controller | mean [in] | sigma_z [in] | strike | holds |")
        print("|---|---|---|---|---|---|---|")
        for f in FACTORS:
            a = scale_hinges(arm, f)
            ks = a.compliance.joint_stiffness() / 1e3  # type: ignore[union-attr]  # the gearboxes' at ∞
            for series in ((False,) if not math.isfinite(f) else (False, True)):
                r = measure(base, a, n, series=series)
                print(f"| {f:g} | {ks[1]:.0f}, {ks[2]:.0f} | {'series' if series else 'gearbox'} | {r['mean']:+.2f} | "
                      f"{r['std']:.2f} | {r['strike']:.3f} | {'yes' if holds(r, ref) else 'no'} |", flush=True)
    if "tubes" in only:
        print("\n| tube | walls [mm] | E [GPa] | k_h2, k_h3 [kN·m/rad] | tube mass 2, 3 [kg] | added [kg] | controller "
              "| mean [in] | sigma_z [in] | strike | holds |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for label, w2, w3, key in TUBES:
            a, m = with_tubes(arm, {2: w2, 3: w3}, MODULI[key])
            added = sum(max(0.0, m[j] - ALLOWANCE[j]) for j in (2, 3))
            p = base if added == 0 else pitch(a)
            kh = np.asarray(a.compliance.hinge) / 1e3  # type: ignore[union-attr]
            for series in (False, True):
                r = measure(p, a, n, series=series)
                print(f"| {label} | {w2 * 1e3:g}, {w3 * 1e3:g} | {MODULI[key] / 1e9:g} | {kh[1]:.0f}, {kh[2]:.0f} | "
                      f"{m[2]:.2f}, {m[3]:.2f} | {added:.2f} | {'series' if series else 'gearbox'} | {r['mean']:+.2f} | "
                      f"{r['std']:.2f} | {r['strike']:.3f} | {'yes' if holds(r, ref) else 'no'} |", flush=True)

    if "final" in only:  # the conclusion's points, 1000 throws each whatever --quick says
        print("\n| final point (1000 throws) | controller | mean [in] | sigma_z [in] | strike |")
        print("|---|---|---|---|---|")
        ref = measure(base, scale_hinges(arm, math.inf), 1000)
        print(f"| gearboxes alone | gearbox | {ref['mean']:+.2f} | {ref['std']:.2f} | {ref['strike']:.3f} |", flush=True)
        for label, w2, w3, key in (TUBES[0], TUBES[3]):
            a, _ = with_tubes(arm, {2: w2, 3: w3}, MODULI[key])
            r = measure(pitch(a), a, 1000, series=True)
            print(f"| {label} | series | {r['mean']:+.2f} | {r['std']:.2f} | {r['strike']:.3f} |", flush=True)
        # the same M55 tube on the design's link masses as they are (its tube at the design file's 1.5 g/cm³ is the
        # 0.48 and 0.26 kg they carry): the point tests/test_compliance_tubes.py asserts
        a, _ = with_tubes(arm, {2: TUBES[3][1], 3: TUBES[3][2]}, MODULI[TUBES[3][3]], add_mass=False)
        r = measure(base, a, 1000, series=True)
        print(f"| {TUBES[3][0]}, link masses as designed | series | {r['mean']:+.2f} | {r['std']:.2f} | "
              f"{r['strike']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
