"""The drive train's compliance: each joint's gearbox torsional stiffness, damping and backlash.

A compliant joint is the two-inertia model of an elastic joint (Spong, "Modeling and control of
elastic joint robots", J. Dyn. Sys. Meas. Control 109, 1987; Siciliano et al. 2009, §8.6 notation
otherwise): the motor (rotor plus gearbox input, reflected to the joint side, J_m = k_r²·I_m) is
a state of its own, θ (the motor angle divided by k_r), coupled to the link angle q through the
gearbox's torsional spring. With δ = θ − q and the gearbox's total play β (backlash), the
torque the gearbox passes to the link is

    τ_e = k·(δ − β/2) + c·δ̇   clipped at ≥ 0,   δ >  β/2 (the teeth touch on one side)
    τ_e = k·(δ + β/2) + c·δ̇   clipped at ≤ 0,   δ < −β/2 (the other side)
    τ_e = 0                                       |δ| ≤ β/2 (inside the play)

(the clip: a contact can push, not pull; with β = 0 the joint is a plain spring-damper and no
clip is applied). The motor sees J_m·θ̈ = τ_gear(τ_m, θ̇) − F(θ̇) − τ_e and the link sees
B_l(q)·q̈ + C(q, q̇)·q̇ + g(q) = τ_e, B_l the mass matrix without the rotors' spin inertia
(:mod:`pitchbot.throwing.sim` integrates it; :mod:`pitchbot.throwing.mujoco_check` builds the
same in MuJoCo).

Figures, in the design file's ``[compliance]`` table::

    [compliance]
    enabled = false        # the closed-loop plant is compliant (PlantConfig(compliance=...) overrides)
    damping_ratio = 0.05   # ESTIMATE: no gearbox datasheet gives a damping figure
    backlash = true        # include the gearboxes' backlash
    notch_q = 0.7          # the controller notches the gearbox modes (ControllerConfig.notch_q)
    [compliance.3]         # a joint whose gearbox is not a catalogue part gives its own figures
    stiffness_nm_per_arcmin = 53
    backlash_arcmin = 3
    source = "ESTIMATE: ..."

A joint whose ``[motor.N]`` names a catalogue gearbox takes the catalogue's torsional rigidity
C_t21 and backlash j_t (:mod:`pitchbot.arm.drive_catalog`, its datasheet named there); a
``[compliance.N]`` table overrides them. The stiffness is the gearbox's alone: the motor shaft,
couplings and link tube are taken as rigid here.

**The links' first bending modes** (optional ``[compliance.link.2]``, ``[compliance.link.3]``: the
upper arm's and forearm's tubes). Each link is split at a torsional spring hinge at its root, just
after the gearbox's output flange, bending in the plane of the arm's motion (about an axis
parallel to joints 2 and 3: the plane the throw's torques and accelerations act in; the
out-of-plane bending is excited only by joint 1, which aims and does not throw, 12 rad/s at
most). The hinge's stiffness is the clamped–free (cantilever) tube's tip stiffness, turned into a
rotation of the rigid link about its root::

    k_h = 3·E·I/L,   I = π/64·(D⁴ − (D − 2t)⁴)                          (:func:`hinge_stiffness`)

(tip force P deflects a cantilever by PL³/(3EI); the hinged rigid link's tip moves L·P·L/k_h).
Boundary condition clamped–free: the tube is bolted to the gearbox's output flange, and the
gearbox is several times stiffer in rotation than the tube (TP300: 2.4e6 N·m/rad against
k_h ≈ 2e5), so the root is clamped; the far end carries the elbow drive or the gripper and ball,
a free end with a tip mass. With a tip mass M on a tube of mass m the hinged link rings at
ω² = k_h/(M·L² + m·L²/3), which is the Rayleigh cantilever-with-end-mass frequency
ω² = 3EI/(L³(M + 33m/140)) (Blevins, Formulas for Natural Frequency and Mode Shape, 1979,
Table 8-8, "0.24 m") to (m/3 − 33m/140)/(2(M + 33m/140)): exact for a massless tube, 1 % low at
the design's elbow (M ≈ 10 kg on a 2.5 kg link), 15 % low for a bare tube (the clamped–free
λ₁ = 1.87510, Blevins Table 8-1) — :func:`cantilever_frequency`. The hinge sits at the root, so
the link's kinematics stay the rigid arm's (the tip deflection L·φ is the tube's; the slope the
next link sees is L·φ's chord, not the beam's 1.5× steeper tip slope) and, the output flange's
inertia being negligible (a massless node between two springs), the gearbox and the tube act as
one spring in series, k = k_g·k_h/(k_g + k_h) (:func:`series_stiffness`; with backlash the dead
zone of width β then k: a massless node carries the same torque through both). The damping ratio
ζ applies to the combined mode (ESTIMATE as before; carbon-fibre laminates are quoted at 0.5–2 %
structural damping, the gearbox's few per cent dominate the series element's loss).

The damping is given as a modal damping ratio ζ of each joint's two-inertia mode, turned into a
damping coefficient c = 2ζ·√(k·J_red), J_red = J_m·J_l/(J_m + J_l), by :func:`damping_coefficient`
(the link inertia J_l is the caller's: the throwing layer uses B_l,jj at the design's release pose).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.units import ARCMIN

if TYPE_CHECKING:
    from pitchbot.arm.drives import Gearbox
    from pitchbot.config import Table

FloatArray = NDArray[np.float64]

__all__ = ["Compliance", "JointOverride", "Tube", "cantilever_frequency", "damping_coefficient", "dump_compliance",
           "hinge_stiffness", "natural_frequency", "parse_compliance", "series_stiffness"]

#: Default modal damping ratio: ESTIMATE. No gearbox document found quotes a damping figure; a few
#: per cent of critical is the order reported for geared servo axes with steel gearing (structural
#: damping), and the throw is insensitive to it at the stiffnesses of the catalogue (docs/throw.md).
DAMPING_RATIO = 0.05


@dataclass(frozen=True)
class JointOverride:
    """A ``[compliance.N]`` table as written (the file's units, N·m/arcmin and arcmin; None = keep
    the catalogue gearbox's figure)."""

    stiffness_nm_per_arcmin: float | None = None
    backlash_arcmin: float | None = None
    source: str = ""


@dataclass(frozen=True)
class Tube:
    """A link's tube as the design file gives it (``[compliance.link.N]``, SI).

    Attributes
    ----------
    outer_diameter, wall : float
        D and wall thickness t [m].
    modulus : float
        Young's modulus E along the tube [Pa].
    source : str
        Where the figures come from, or ESTIMATE and how.
    """

    outer_diameter: float
    wall: float
    modulus: float
    source: str = ""

    def __post_init__(self) -> None:
        if not (0 < self.wall <= 0.5 * self.outer_diameter):
            raise ValueError(f"tube wall {self.wall!r} m must be > 0 and at most half the outer diameter "
                             f"{self.outer_diameter!r} m")
        if not self.modulus > 0:
            raise ValueError(f"tube modulus must be > 0 Pa, got {self.modulus!r}")

    @property
    def second_moment(self) -> float:
        """Area moment I = π/64·(D⁴ − (D − 2t)⁴) [m⁴] of the annulus about a diameter."""
        d_in = self.outer_diameter - 2.0 * self.wall
        return math.pi / 64.0 * (self.outer_diameter ** 4 - d_in ** 4)

    @property
    def flexural_rigidity(self) -> float:
        """E·I [N·m²]."""
        return self.modulus * self.second_moment


def hinge_stiffness(tube: Tube, length: float) -> float:
    """k_h = 3EI/L [N·m/rad]: the root hinge of a rigid link of ``length`` L [m] whose tip moves as
    the clamped–free tube's under a tip force (module docstring)."""
    if not length > 0:
        raise ValueError(f"link length must be > 0 m, got {length!r}")
    return 3.0 * tube.flexural_rigidity / length


def series_stiffness(k1: ArrayLike, k2: ArrayLike) -> FloatArray:
    """k₁k₂/(k₁ + k₂) [N·m/rad]: two springs in series through a massless node (∞ leaves the other)."""
    a, b = np.asarray(k1, dtype=float), np.asarray(k2, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = 1.0 / (1.0 / a + 1.0 / b)
    return np.asarray(out, dtype=float)


def cantilever_frequency(flexural_rigidity: float, length: float, tip_mass: float, beam_mass: float) -> float:
    """ω [rad/s] of a uniform clamped–free beam with an end mass, Rayleigh's estimate with the static
    deflection curve: ω² = 3EI/(L³(M + 33m/140)) (Blevins 1979, Table 8-8; exact as m → 0, 1.5 % high
    at M = 0 against λ₁ = 1.87510: ω = λ₁²√(EI/(mL³)), Rayleigh's estimate being an upper bound)."""
    return math.sqrt(3.0 * flexural_rigidity / (length ** 3 * (tip_mass + 33.0 / 140.0 * beam_mass)))


@dataclass(frozen=True)
class Compliance:
    """The joints' compliance as the design gives it (SI, joint side).

    Attributes
    ----------
    enabled : bool
        Whether the design's closed-loop plant is compliant by default.
    stiffness : tuple of 3 float
        Torsional stiffness k of each joint's gearbox at its output [N·m/rad]; 0 = unknown (a
        joint without a catalogue gearbox or ``[compliance.N]`` figures, allowed only while
        ``enabled`` is false: :attr:`missing`).
    backlash : tuple of 3 float
        Total play β [rad] (0 with ``include_backlash`` off).
    damping_ratio : float
        ζ of each joint's two-inertia mode.
    include_backlash : bool
    sources : tuple of 3 str
        Where each joint's figures come from.
    overrides : tuple of 3 (JointOverride or None)
        The ``[compliance.N]`` tables as given (for writing the file back).
    notch_q : float or None
        Quality of the notch the design's controller puts on each joint's gearbox mode when the
        compliance is enabled (:class:`pitchbot.throwing.configs.ControllerConfig`); None = none.
    tubes : tuple of 3 (Tube or None)
        The links' tubes (``[compliance.link.N]``; only links 2 and 3 may have one).
    hinge : tuple of 3 float
        Each joint's link root-hinge stiffness k_h = 3EI/L [N·m/rad] (:func:`hinge_stiffness`, L the
        link's DH length); ∞ where the link has no tube (rigid).
    link_modes : bool
        Whether the compliant plant includes the links' bending hinges (``link_modes``, default true
        when a tube is given).
    """

    enabled: bool
    stiffness: tuple[float, float, float]
    backlash: tuple[float, float, float]
    damping_ratio: float = DAMPING_RATIO
    include_backlash: bool = True
    sources: tuple[str, str, str] = ("", "", "")
    overrides: tuple[JointOverride | None, JointOverride | None, JointOverride | None] = (None, None, None)
    notch_q: float | None = None
    tubes: tuple[Tube | None, Tube | None, Tube | None] = (None, None, None)
    hinge: tuple[float, float, float] = (math.inf, math.inf, math.inf)
    link_modes: bool = False

    def __post_init__(self) -> None:
        for name in ("stiffness", "backlash"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise ValueError(f"compliance {name} must be 3 finite numbers ≥ 0 (SI), got {getattr(self, name)!r}")
        if not (math.isfinite(self.damping_ratio) and self.damping_ratio >= 0):
            raise ValueError(f"compliance damping_ratio must be finite and ≥ 0, got {self.damping_ratio!r}")
        if self.enabled and self.missing:
            raise ValueError(f"compliance is enabled but joint(s) {self.missing} have no gearbox stiffness")

    def joint_stiffness(self, link_modes: bool | None = None) -> FloatArray:
        """Per joint (3,) the spring between motor and link [N·m/rad]: the gearbox's, in series with its
        link's root hinge (:func:`series_stiffness`) when ``link_modes`` (default the design's)."""
        on = self.link_modes if link_modes is None else link_modes
        k = np.asarray(self.stiffness, dtype=float)
        return series_stiffness(k, np.asarray(self.hinge, dtype=float)) if on else k

    @property
    def missing(self) -> list[int]:
        """Joints (1-based) whose gearbox figures are unknown."""
        return [j for j, k in enumerate(self.stiffness, start=1) if k == 0.0]


def natural_frequency(stiffness: ArrayLike, motor_inertia: ArrayLike, link_inertia: ArrayLike) -> FloatArray:
    """ω = √(k·(1/J_m + 1/J_l)) [rad/s] of a two-inertia system (motor and link on a spring).

    The relative coordinate δ = θ − q of J_m·θ̈ = −k·δ, J_l·q̈ = k·δ obeys δ̈ = −k(1/J_m + 1/J_l)·δ
    (Spong 1987; the textbook two-mass oscillator).
    """
    k, jm, jl = (np.asarray(x, dtype=float) for x in (stiffness, motor_inertia, link_inertia))
    return np.asarray(np.sqrt(k * (1.0 / jm + 1.0 / jl)), dtype=float)


def damping_coefficient(damping_ratio: float, stiffness: ArrayLike, motor_inertia: ArrayLike,
                        link_inertia: ArrayLike) -> FloatArray:
    """c = 2ζ·√(k·J_red) [N·m·s/rad], J_red = J_m·J_l/(J_m + J_l): the damper giving the
    two-inertia mode (:func:`natural_frequency`) the damping ratio ζ."""
    k, jm, jl = (np.asarray(x, dtype=float) for x in (stiffness, motor_inertia, link_inertia))
    return np.asarray(2.0 * damping_ratio * np.sqrt(k * jm * jl / (jm + jl)), dtype=float)


def parse_compliance(t: Table | None, gearboxes: tuple[Gearbox | None, ...],
                     lengths: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Compliance | None:
    """The ``[compliance]`` table of a design file (None when absent: the design is rigid only).

    ``gearboxes``: each joint's catalogue gearbox (None where the motor names none); ``lengths``:
    each link's DH length [m] (0, a2, a3), the tubes' bending length.
    """
    if t is None:
        return None
    enabled = t.boolean("enabled", default=True, what="whether the closed-loop plant is compliant")
    zeta = t.number("damping_ratio", what="the modal damping ratio of each joint's gearbox mode", ge=0, le=1,
                    default=DAMPING_RATIO)
    with_backlash = t.boolean("backlash", default=True, what="whether the gearboxes' backlash is modelled")
    notch_q = t.number("notch_q", gt=0, le=100, default=None, what="the quality of the controller's gearbox notch")
    k, b, src, ovr = [], [], [], []
    for j, gb in enumerate(gearboxes, start=1):
        sub = t.table(str(j), what=f"joint {j}'s gearbox compliance", optional=True)
        o = None
        if sub is not None:
            o = JointOverride(
                stiffness_nm_per_arcmin=(None if not sub.has("stiffness_nm_per_arcmin") else sub.number(
                    "stiffness_nm_per_arcmin", unit="N·m/arcmin", gt=0, le=1e6,
                    what="the torsional stiffness at the gearbox output")),
                backlash_arcmin=(None if not sub.has("backlash_arcmin") else sub.number(
                    "backlash_arcmin", unit="arcmin", ge=0, le=600, what="the total play")),
                source=sub.string("source", what="the document the figures come from, or ESTIMATE and how"))
            sub.finish()
        kj = gb.stiffness if gb is not None else None
        bj = gb.backlash if gb is not None else None
        if o is not None and o.stiffness_nm_per_arcmin is not None:
            kj = o.stiffness_nm_per_arcmin / ARCMIN
        if o is not None and o.backlash_arcmin is not None:
            bj = o.backlash_arcmin * ARCMIN
        if (kj is None or bj is None) and enabled:
            missing = "stiffness_nm_per_arcmin" if kj is None else "backlash_arcmin"
            raise t.error(f"{j}.{missing}", f"missing: joint {j} names no catalogue gearbox to take it from "
                          "and the compliance is enabled",
                          f"add [compliance.{j}] with stiffness_nm_per_arcmin, backlash_arcmin and source, "
                          f"name a catalog_gearbox in [motor.{j}], or set enabled = false")
        k.append(kj if kj is not None and bj is not None else 0.0)  # 0: unknown (Compliance.missing)
        b.append(bj if bj is not None and kj is not None and with_backlash else 0.0)
        src.append(o.source if o is not None and o.source else (gb.source if gb is not None else ""))
        ovr.append(o)
    tubes: list[Tube | None] = [None, None, None]
    lt = t.table("link", what="the links' tubes (their first bending modes)", optional=True)
    if lt is not None:
        for j in (2, 3):
            sub = lt.table(str(j), what=f"link {j}'s tube", optional=True)
            if sub is None:
                continue
            d = sub.number("outer_diameter", unit="m", gt=0, le=1.0, what=f"link {j}'s tube outer diameter")
            w = sub.number("wall", unit="m", gt=0, what=f"link {j}'s tube wall thickness")
            if w > 0.5 * d:
                raise sub.error("wall", f"{w:g} m is more than half the outer diameter {d:g} m",
                                "give the wall thickness (a solid rod has wall = outer_diameter / 2)")
            e = sub.number("modulus", unit="Pa", gt=1e8, le=1e12, what=f"link {j}'s tube Young's modulus along it")
            tubes[j - 1] = Tube(outer_diameter=d, wall=w, modulus=e,
                                source=sub.string("source", what="the document the figures come from, or ESTIMATE and how"))
            sub.finish()
        if lt.has("1"):
            raise lt.error("1", "link 1 is the turret: only links 2 and 3 (the tubes) have bending modes here",
                           "remove [compliance.link.1]")
        lt.finish()
    hinge = [math.inf, math.inf, math.inf]
    for j, tube in enumerate(tubes):
        if tube is not None:
            if not lengths[j] > 0:
                raise t.error(f"link.{j + 1}", f"link {j + 1} has no length to bend over", "give the arm's [dh] lengths")
            hinge[j] = hinge_stiffness(tube, lengths[j])
    link_modes = t.boolean("link_modes", default=any(x is not None for x in tubes),
                           what="whether the compliant plant includes the links' bending hinges")
    if link_modes and not any(x is not None for x in tubes):
        raise t.error("link_modes", "true, but no [compliance.link.2] or [compliance.link.3] tube is given",
                      "add the tubes' outer_diameter, wall, modulus and source, or set link_modes = false")
    t.finish(allowed=("1", "2", "3", "link"))
    return Compliance(enabled=enabled, stiffness=(k[0], k[1], k[2]), backlash=(b[0], b[1], b[2]),
                      damping_ratio=zeta, include_backlash=with_backlash, sources=(src[0], src[1], src[2]),
                      overrides=(ovr[0], ovr[1], ovr[2]), notch_q=notch_q, tubes=(tubes[0], tubes[1], tubes[2]),
                      hinge=(hinge[0], hinge[1], hinge[2]), link_modes=link_modes)


def dump_compliance(c: Compliance | None) -> list[str]:
    """TOML lines of the ``[compliance]`` table (none for a rigid-only design)."""
    if c is None:
        return []
    import json

    lines = ["[compliance]", f"enabled = {'true' if c.enabled else 'false'}",
             f"damping_ratio = {c.damping_ratio!r}", f"backlash = {'true' if c.include_backlash else 'false'}"]
    if c.notch_q is not None:
        lines.append(f"notch_q = {c.notch_q!r}")
    for j, o in enumerate(c.overrides, start=1):
        if o is None:
            continue
        lines += ["", f"[compliance.{j}]"]
        if o.stiffness_nm_per_arcmin is not None:
            lines.append(f"stiffness_nm_per_arcmin = {o.stiffness_nm_per_arcmin!r}")
        if o.backlash_arcmin is not None:
            lines.append(f"backlash_arcmin = {o.backlash_arcmin!r}")
        lines.append(f"source = {json.dumps(o.source)}")
    if any(x is not None for x in c.tubes):
        lines.insert(lines.index(f"backlash = {'true' if c.include_backlash else 'false'}") + 1,
                     f"link_modes = {'true' if c.link_modes else 'false'}  "
                     "# the links' first bending modes (root hinges k_h = 3EI/L in series with the gearboxes)")
    for j, tube in enumerate(c.tubes, start=1):
        if tube is None:
            continue
        lines += ["", f"[compliance.link.{j}]",
                  f"# link {j}'s tube, clamped at the gearbox flange: outer diameter and wall [m], Young's modulus [Pa]",
                  f"outer_diameter = {tube.outer_diameter!r}", f"wall = {tube.wall!r}", f"modulus = {tube.modulus!r}",
                  f"source = {json.dumps(tube.source)}"]
    return lines
