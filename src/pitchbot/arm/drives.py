"""Servo motor + drive + planetary gearbox: torque–speed envelopes, heat and gearbox limits.

Pure maths on frozen dataclasses, SI inside (rad/s, N·m, A rms, V, Ω, H, W, J/K, K/W);
temperatures are absolute in °C (the datasheets' and copper's reference scale) and their
differences in K. Reading the catalogue is :mod:`pitchbot.arm.drive_catalog`.

Conventions (stated once, used everywhere)
-------------------------------------------
* Currents are sinusoidal **rms phase** currents, as servo datasheets give them
  (Beckhoff AM8000 "Technical terms": I0rms, I0max are "sinusoidal ... RMS value").
* ``ke`` is the back-EMF constant as datasheets give it: **rms line-to-line** volts per
  rad/s (Beckhoff/Kollmorgen: "effective sinusoidal value between two terminals"; Siemens
  1FK7/1FT7: "phase-to-phase RMS motor terminal voltage").
* ``resistance`` and ``inductance`` are **per phase of the star equivalent** (Siemens gives
  R_ph and the rotating-field inductance L_D directly; Kollmorgen/Beckhoff/WITTENSTEIN give
  terminal-to-terminal values, which are twice the phase values: halve them on input).

PMSM relations used (surface-magnet, non-salient machine, field-oriented control with
i_d = 0, sinusoidal commutation; e.g. Krishnan, *Permanent Magnet Synchronous and Brushless
DC Motor Drives*, CRC 2010, ch. 3; Mohan, *Advanced Electric Drives*, Wiley 2014, ch. 5):

* flux linkage per phase λ (peak, Wb-turn), p pole pairs, mechanical speed ω, electrical
  ω_e = p·ω. Phase back-EMF peak E = p·λ·ω; rms line-line ke·ω = √3·E/√2.
* torque T = (3/2)·p·λ·i_q with i_q the peak phase current = √2·I_rms, hence
  **kt = √3·ke** (N·m per A rms, ke in V rms line-line per rad/s). Kollmorgen's AKD manual
  writes the same as Kt = 60·√3·Ui/(2π·n) (AKD BASIC User Guide, MOTOR.KT, 2012, p. 346).
* steady-state phasor voltage with i_d = 0 (peak phase quantities):
  V² = (R·i_q + p·λ·ω)² + (ω_e·L·i_q)², to be kept below the inverter's maximum phase
  voltage V_max = m·U_dc/√3 (space-vector modulation in its linear range, m ≤ 1; Holtz,
  "Pulsewidth modulation for electronic power conversion", Proc. IEEE 82(8), 1994).
  In braking (i_q against ω) the resistive drop changes sign and more current fits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pitchbot.arm import drive_kernels as _kernels
from pitchbot.config import ConfigError

__all__ = [
    "ALPHA_COPPER",
    "Drive",
    "Gearbox",
    "GearboxReport",
    "Motor",
    "Thermal",
    "campaign_temperature",
    "check_gearbox",
    "check_pairing",
    "copper_loss",
    "current_available",
    "current_of_torque",
    "pitches_from_cold",
    "simulate_thermal",
    "speed_losses",
    "speed_losses_from_rated_point",
    "sustained_pitch_rate",
    "thermal_from_datasheet",
    "torque_available",
    "torque_constant",
    "torque_continuous_available",
    "torque_of_current",
    "voltage_row",
    "voltage_usage",
    "winding_peak",
    "winding_steady_state",
]

FloatArray = NDArray[np.float64]

ALPHA_COPPER: Final = 0.00393
"""Temperature coefficient of copper resistance at 20 °C [1/K] (annealed copper, IACS)."""

_SQRT2: Final = math.sqrt(2.0)
_SQRT3: Final = math.sqrt(3.0)


def _positive(source: str, obj: object, names: tuple[str, ...], fix: str) -> None:
    for name in names:
        v = getattr(obj, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ConfigError(source, name, f"must be a finite number > 0, got {v!r}", fix)


@dataclass(frozen=True)
class Motor:
    """A permanent-magnet synchronous servo motor from its datasheet (SI; see module docstring).

    Attributes
    ----------
    name : str
        Catalogue key or order code (used in error messages).
    kt : float
        Torque constant [N·m/A rms] (datasheet K_T, valid up to ``current_knee``).
    ke : float
        Back-EMF constant [V rms line-line per rad/s] (datasheet K_E / (1000 rpm in rad/s)).
    resistance : float
        Phase resistance at 20 °C [Ω] (star equivalent).
    inductance : float
        Phase (synchronous, rotating-field) inductance [H].
    pole_pairs : int
        Number of pole pairs p.
    current_continuous : float
        Standstill (stall) current I0 [A rms] at the rated winding rise.
    current_peak : float
        Peak current I0max [A rms].
    torque_peak : float
        Peak torque at ``current_peak`` [N·m]; below kt·I_peak where the iron saturates.
    speed_max : float
        Maximum permissible speed [rad/s].
    rotor_inertia : float
        Rotor inertia [kg·m²].
    current_knee : float
        Current up to which T = kt·I holds [A rms]; 0 means 2·I0 (Kollmorgen AKM manual:
        "M = I × K_T (up to I = 2 × I0)"; Siemens 1FT7: kT "applies up to approx. 2·M0").
    iron_loss_hysteresis, iron_loss_eddy : float
        Speed-dependent losses P = k_h·|ω| + k_e·ω² [W/(rad/s)], [W/(rad/s)²] (iron and
        bearing friction lumped); 0 when the datasheet gives no data to estimate them from.
    source : str
        Where the figures come from.
    """

    name: str
    kt: float
    ke: float
    resistance: float
    inductance: float
    pole_pairs: int
    current_continuous: float
    current_peak: float
    torque_peak: float
    speed_max: float
    rotor_inertia: float
    current_knee: float = 0.0
    iron_loss_hysteresis: float = 0.0
    iron_loss_eddy: float = 0.0
    kt_ke_tolerance: float = 0.10
    source: str = ""

    def __post_init__(self) -> None:
        src = f"motor {self.name!r}"
        _positive(src, self, ("kt", "ke", "resistance", "inductance", "current_continuous",
                              "current_peak", "torque_peak", "speed_max", "rotor_inertia"),
                  "give the datasheet value in SI units (see pitchbot.arm.drives.Motor)")
        if not (isinstance(self.pole_pairs, int) and self.pole_pairs >= 1):
            raise ConfigError(src, "pole_pairs", f"must be an integer ≥ 1, got {self.pole_pairs!r}",
                              "give the number of pole PAIRS (half the datasheet's pole count 2p)")
        for name in ("current_knee", "iron_loss_hysteresis", "iron_loss_eddy"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(src, name, f"must be finite and ≥ 0, got {v!r}", "give 0 if unknown")
        if self.current_peak < self.current_continuous:
            raise ConfigError(src, "current_peak",
                              f"peak current {self.current_peak:g} A is below the continuous "
                              f"{self.current_continuous:g} A", "swap them or check the datasheet")
        expected = _SQRT3 * self.ke
        if abs(self.kt / expected - 1.0) > self.kt_ke_tolerance:
            raise ConfigError(
                src, "ke",
                f"kt = {self.kt:.4g} N·m/A and ke = {self.ke:.4g} V·s/rad disagree: a PMSM has "
                f"kt = √3·ke = {expected:.4g} N·m/A (off by {100 * (self.kt / expected - 1):+.1f} %, "
                f"tolerance ±{100 * self.kt_ke_tolerance:.0f} %)",
                "ke must be rms line-to-line volts per rad/s (datasheet V/1000 rpm ÷ 104.72); "
                "if the datasheet gives phase or peak values, convert them")
        if self.torque_peak > self.kt * self.current_peak * (1.0 + self.kt_ke_tolerance):
            raise ConfigError(src, "torque_peak",
                              f"{self.torque_peak:g} N·m exceeds kt·I_peak = "
                              f"{self.kt * self.current_peak:.4g} N·m", "check torque_peak and current_peak")

    @property
    def knee(self) -> float:
        """Current where the torque constant starts to fall [A rms]."""
        k = self.current_knee or 2.0 * self.current_continuous
        return min(k, self.current_peak)

    @property
    def saturation_slope(self) -> float:
        """dT/dI above the knee [N·m/A], to the datasheet's (I_peak, T_peak); 0 if the knee is the peak."""
        k = self.knee
        return (self.torque_peak - self.kt * k) / (self.current_peak - k) if self.current_peak > k else 0.0

    @property
    def flux_linkage(self) -> float:
        """Peak phase flux linkage times pole pairs, p·λ = √2·ke/√3 [V·s/rad]."""
        return _SQRT2 * self.ke / _SQRT3

    @property
    def torque_continuous(self) -> float:
        """Standstill torque M0 = kt·I0 [N·m] (Beckhoff AM8000 technical terms)."""
        return self.kt * self.current_continuous


@dataclass(frozen=True)
class Drive:
    """A servo drive (inverter axis) on a DC bus.

    Attributes
    ----------
    name : str
    current_continuous, current_peak : float
        Rated and peak output current [A rms].
    bus_voltage : float
        DC-link voltage U_dc [V].
    modulation : float
        Usable fraction of the space-vector limit U_dc/√3 for the phase voltage peak
        (1.0 = linear SVPWM; less for dead time and control headroom).
    source : str
    """

    name: str
    current_continuous: float
    current_peak: float
    bus_voltage: float
    modulation: float = 1.0
    source: str = ""

    def __post_init__(self) -> None:
        src = f"drive {self.name!r}"
        _positive(src, self, ("current_continuous", "current_peak", "bus_voltage", "modulation"),
                  "give the drive datasheet value (A rms, V DC)")
        if self.modulation > 2.0 / _SQRT3:
            raise ConfigError(src, "modulation", f"{self.modulation:g} exceeds the six-step limit 2/√3",
                              "use ≤ 1.0 (linear space-vector modulation)")
        if self.current_peak < self.current_continuous:
            raise ConfigError(src, "current_peak", "below the continuous current", "check the datasheet")

    @property
    def phase_voltage_max(self) -> float:
        """Peak phase voltage the inverter can impress, m·U_dc/√3 [V]."""
        return self.modulation * self.bus_voltage / _SQRT3


def check_pairing(motor: Motor, drive: Drive, *, allow_weaker_drive: bool = False) -> None:
    """Reject a drive that cannot supply its motor's rated currents.

    Raises
    ------
    ConfigError
        If the drive's peak (or continuous) current is below the motor's, unless
        ``allow_weaker_drive`` (a deliberately current-limited pairing, as Siemens' recommended
        Motor Modules sometimes are).
    """
    if allow_weaker_drive:
        return
    src = f"drive {drive.name!r} for motor {motor.name!r}"
    for key, d, m in (("current_peak", drive.current_peak, motor.current_peak),
                      ("current_continuous", drive.current_continuous, motor.current_continuous)):
        if d < m:
            raise ConfigError(src, key, f"the drive gives {d:g} A, the motor is rated {m:g} A",
                              f"choose a drive with {key} ≥ {m:g} A, or accept the current-limited "
                              "pairing explicitly (allow_weaker_drive = true)")


# -- torque and current ------------------------------------------------------------------------

def torque_of_current(motor: Motor, current: ArrayLike) -> FloatArray:
    """Shaft torque [N·m] at rms current ``current`` (shape (...,)), with saturation.

    Linear T = kt·I up to the knee, then a straight line to the datasheet's
    (I_peak, T_peak) point: the piecewise-linear form of Siemens' M/I characteristic
    (1FT7 Configuration Manual 01/2009, §4.1, "Typical M/I characteristic", p. 78), which
    Kollmorgen states as "M = I × K_T (up to I = 2 × I0)". Odd in the current.
    """
    i = np.asarray(current, dtype=float)
    return np.sign(i) * _kernels.saturated_torque(motor.kt, motor.knee, motor.saturation_slope, i)


def _saturation_slope(motor: Motor) -> float:
    """dT/dI above the knee [N·m/A] (kt when the datasheet's peak is at or below the knee)."""
    k = motor.knee
    return (motor.torque_peak - motor.kt * k) / (motor.current_peak - k) if motor.current_peak > k else motor.kt


def current_of_torque(motor: Motor, torque: ArrayLike) -> FloatArray:
    """Inverse of :func:`torque_of_current` [A rms]; beyond T_peak it extrapolates the last slope."""
    t = np.asarray(torque, dtype=float)
    a = np.abs(t)
    k = motor.knee
    t_knee = motor.kt * k
    i = np.where(a <= t_knee, a / motor.kt, k + (a - t_knee) / _saturation_slope(motor))
    return np.sign(t) * i


def torque_constant(motor: Motor, current: ArrayLike) -> FloatArray:
    """Effective torque constant T(I)/I [N·m/A] (falls above the knee)."""
    i = np.maximum(np.abs(np.asarray(current, dtype=float)), 1e-12)
    return torque_of_current(motor, i) / i


def current_available(motor: Motor, drive: Drive, speed: ArrayLike, *, braking: bool = False) -> FloatArray:
    """Largest rms current the bus can force at mechanical speed ``speed`` [rad/s], shape (...,).

    Solves (±R·i + p·λ·|ω|)² + (p·|ω|·L·i)² = V_max² for the peak phase current i ≥ 0
    (module docstring; :func:`pitchbot.arm.drive_kernels.voltage_current`, the kernel the
    closed-loop plant shares), '+' motoring, '−' braking, then applies the current limit
    min(I_motor_peak, I_drive_peak) and zero beyond the motor's maximum speed.
    """
    w = np.abs(np.asarray(speed, dtype=float))
    i_rms = _kernels.voltage_current(motor.resistance, motor.flux_linkage, motor.pole_pairs * motor.inductance,
                                     drive.phase_voltage_max, w, -1.0 if braking else 1.0)
    i_lim = min(motor.current_peak, drive.current_peak)
    return np.where(w <= motor.speed_max, np.minimum(i_rms, i_lim), 0.0)


def torque_available(motor: Motor, drive: Drive, speed: ArrayLike, *, braking: bool = False) -> FloatArray:
    """Peak (intermittent) torque magnitude [N·m] available at ``speed`` [rad/s], shape (...,).

    The servo maker's peak curve: current limit at low speed, then the voltage limit of
    :func:`current_available` as back-EMF and ω·L·I use up the bus. ``braking=True`` gives
    the generating quadrant (torque against the motion), where more is available.
    """
    return torque_of_current(motor, current_available(motor, drive, speed, braking=braking))


def voltage_row(motor: Motor, drive: Drive) -> FloatArray:
    """The constants of :func:`pitchbot.arm.drive_kernels.voltage_torque`, shape (7,).

    In the order of :data:`pitchbot.arm.drive_kernels.VOLTAGE_COLUMNS`: R, p·λ, p·L, V_max,
    kt, knee, saturation slope. The closed-loop plant limits each joint's delivered torque
    with them (:mod:`pitchbot.throwing.sim`).
    """
    return np.array([motor.resistance, motor.flux_linkage, motor.pole_pairs * motor.inductance,
                     drive.phase_voltage_max, motor.kt, motor.knee, motor.saturation_slope])


def voltage_usage(motor: Motor, drive: Drive, torque: Any, speed: Any, *, smooth: float = 0.0,
                  sqrt: Callable[[Any], Any] = np.sqrt) -> Any:
    """Fraction of the inverter's voltage circle used, (v_q² + v_d²) / V_max², at signed torque and speed.

    The voltage limit of :func:`current_available` written as one smooth expression in the
    *signed* motor torque T [N·m] and speed ω [rad/s], for an optimiser's constraint
    ``voltage_usage ≤ 1``: i_q = √2·I(T) (peak phase current with saturation, signed as T),
    v_q = R·i_q + p·λ·ω, v_d = −p·ω·L·i_q (module docstring). The signs select the quadrant by
    themselves: with T·ω ≥ 0 (motoring) the resistive drop adds to the back-EMF, in braking
    it subtracts. Works on NumPy arrays and on CasADi symbols alike (pass ``sqrt=casadi.sqrt``).

    Below the no-load speed (p·λ·|ω| < V_max) the usage grows with |T| at any fixed ω, so
    ``usage ≤ 1`` is exactly ``|T| ≤`` the voltage-limited peak curve
    (:func:`torque_available` before its current limit). Above it, motoring is impossible and
    braking is allowed only between the quadratic's two roots (:func:`current_available`
    allows below the smaller root too): stricter, never looser.

    Parameters
    ----------
    torque, speed : array_like or casadi.SX
        Signed motor-shaft torque [N·m] and mechanical speed [rad/s], broadcastable.
    smooth : float
        δ [N·m] of the smooth ramp max(0, x) ≈ (x + √(x² + δ²))/2 in the saturation knee of
        I(T); 0 is the exact piecewise-linear :func:`current_of_torque`. The smooth ramp is
        never below the exact one and at most δ/2 above it, so the current is overestimated by
        at most (1/slope − 1/kt)·δ/2 (conservative) and underestimated by at most
        (1/slope − 1/kt)·δ²/(4·T_knee) on the far side of zero torque. Where the datasheet's
        peak torque per amp above the knee exceeds kt (slope > kt, e.g. the AM8074-0T's
        355 N·m at 180 A against kt = 1.85 N·m/A), the smooth ramp would underestimate the
        current near the knee; with ``smooth > 0`` such a motor is taken as linear, I = T/kt
        above the knee too: more current than the datasheet's, never less (conservative).
    sqrt : callable
        Square root for the smooth ramp (``casadi.sqrt`` for symbols).

    Returns
    -------
    array_like or casadi.SX
        (v_q² + v_d²) / V_max², broadcast shape; ≤ 1 is inside the voltage limit.
    """
    t_knee = motor.kt * motor.knee
    gain = 1.0 / _saturation_slope(motor) - 1.0 / motor.kt  # extra A per N·m above the knee
    if smooth > 0.0:  # the optimiser's form: never less current than the exact one (docstring)
        gain = max(gain, 0.0)

    def ramp(x: Any) -> Any:
        return (x + sqrt(x * x + smooth * smooth)) / 2.0

    i_q = _SQRT2 * (torque / motor.kt + gain * (ramp(torque - t_knee) - ramp(-torque - t_knee)))
    v_q = motor.resistance * i_q + motor.flux_linkage * speed
    v_d = motor.pole_pairs * speed * motor.inductance * i_q
    return (v_q * v_q + v_d * v_d) / drive.phase_voltage_max ** 2


def speed_losses(motor: Motor, speed: ArrayLike) -> FloatArray:
    """Iron + friction losses P = k_h·|ω| + k_e·ω² [W] (Steinmetz's hysteresis and eddy split)."""
    w = np.abs(np.asarray(speed, dtype=float))
    return motor.iron_loss_hysteresis * w + motor.iron_loss_eddy * w * w


def copper_loss(motor: Motor, current: ArrayLike, winding_c: ArrayLike) -> FloatArray:
    """Copper loss 3·I²·R(T) [W], R(T) = R20·(1 + α·(T − 20 °C)), α = :data:`ALPHA_COPPER`."""
    i = np.asarray(current, dtype=float)
    return 3.0 * i * i * motor.resistance * (1.0 + ALPHA_COPPER * (np.asarray(winding_c, float) - 20.0))


# -- thermal ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Thermal:
    """Two-node thermal network: winding (C_w) —R_wh— housing (C_h) —R_ha— ambient.

    Copper loss enters the winding node; speed-dependent (iron, friction) losses enter the
    housing node, since they arise in the stator laminations and bearings pressed into it
    (a modelling choice; the datasheets lump the two). The classic lumped-parameter motor
    model, e.g. maxon's "thermal resistance winding–housing / housing–ambient" and
    "thermal time constant winding / motor" (maxon EC motor datasheets, thermal data).

    Attributes
    ----------
    r_wh, r_ha : float
        Thermal resistances [K/W].
    c_w, c_h : float
        Heat capacities [J/K].
    ambient_c : float
        Ambient temperature [°C].
    winding_max_c : float
        Winding temperature limit [°C].
    source : str
    """

    r_wh: float
    r_ha: float
    c_w: float
    c_h: float
    ambient_c: float = 40.0
    winding_max_c: float = 140.0
    source: str = ""

    def __post_init__(self) -> None:
        _positive("thermal model", self, ("r_wh", "r_ha", "c_w", "c_h"),
                  "give positive thermal resistances [K/W] and capacities [J/K]")
        if not (math.isfinite(self.ambient_c) and math.isfinite(self.winding_max_c)
                and self.winding_max_c > self.ambient_c):
            raise ConfigError("thermal model", "winding_max_c",
                              f"{self.winding_max_c!r} °C must be finite and above ambient {self.ambient_c!r} °C",
                              "give the insulation limit, e.g. ambient + 100 K")

    @property
    def r_total(self) -> float:
        """Winding–ambient resistance [K/W]."""
        return self.r_wh + self.r_ha


def _matrix(th: Thermal, p20: float) -> FloatArray:
    """State matrix of d[T_w, T_h]/dt for copper loss P = p20·(1 + α·(T_w − 20))."""
    return np.array([[(-1.0 / th.r_wh + ALPHA_COPPER * p20) / th.c_w, 1.0 / (th.r_wh * th.c_w)],
                     [1.0 / (th.r_wh * th.c_h), -(1.0 / th.r_wh + 1.0 / th.r_ha) / th.c_h]])


def _forcing(th: Thermal, p20: float, p_h: float) -> FloatArray:
    return np.array([p20 * (1.0 - 20.0 * ALPHA_COPPER) / th.c_w, (p_h + th.ambient_c / th.r_ha) / th.c_h])


def _affine_step(a: FloatArray, b: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
    """Exact map x(t) = Φ·x(0) + ψ of dx/dt = A·x + b over a time t (augmented expm)."""
    from scipy.linalg import expm  # local: scipy is only needed here

    m = np.zeros((3, 3))
    m[:2, :2], m[:2, 2] = a, b
    e = expm(m * t)
    return e[:2, :2], e[:2, 2]


def winding_steady_state(motor: Motor, th: Thermal, current: float, speed: float = 0.0) -> float:
    """Steady winding temperature [°C] at constant rms ``current`` and ``speed``.

    T_w = T_a + R_total·P_cu(T_w) + R_ha·P_fe, solved exactly (P_cu is affine in T_w).
    Returns ``inf`` past thermal runaway (α·P20·R_total ≥ 1).
    """
    p20 = 3.0 * current * current * motor.resistance
    g = ALPHA_COPPER * p20 * th.r_total
    if g >= 1.0:
        return math.inf
    base = th.ambient_c + th.r_total * p20 * (1.0 - 20.0 * ALPHA_COPPER) + th.r_ha * float(speed_losses(motor, speed))
    return base / (1.0 - g)


def thermal_from_datasheet(motor: Motor, *, tau_th: float, r_th: float | None = None,
                           ambient_c: float = 40.0, winding_max_c: float = 140.0,
                           winding_fraction: float = 0.4, tau_winding: float | None = None,
                           source: str = "") -> Thermal:
    """A two-node :class:`Thermal` equivalent of a datasheet's one-node data.

    Datasheets give a thermal time constant t_th ("the time for the cold motor, under a load
    of I0, to heat up to 0.63 × the rated overtemperature", Kollmorgen AKM / Beckhoff AM8000
    technical terms) and sometimes a winding–ambient resistance R_th. From them:

    * R_th, if absent, from the continuous rating: the rated rise (winding_max − ambient)
      is reached at I0, so R_th = ΔT / (3·I0²·R(T_max)) (an estimate: it assumes no
      iron loss at standstill).
    * R_wh = winding_fraction·R_th, R_ha = the rest (an estimate: datasheets do not split it).
    * C_w from the winding's own time constant τ_w = R_wh·C_w (default t_th/30, an estimate),
      then C_h solved so that a step of I0 from cold reaches 63 % of its final rise at
      exactly t_th (bisection on C_h, each t63 the root of the closed-form step response), the
      datasheet's definition.
    """
    from scipy.optimize import brentq

    dt_rated = winding_max_c - ambient_c
    if r_th is None:
        r_th = dt_rated / (3.0 * motor.current_continuous ** 2 * motor.resistance
                           * (1.0 + ALPHA_COPPER * (winding_max_c - 20.0)))
    if not (0.0 < winding_fraction < 1.0):
        raise ConfigError(source or "thermal model", "winding_fraction", f"{winding_fraction!r} not in (0, 1)",
                          "give the winding–housing share of R_th, e.g. 0.4")
    r_wh, r_ha = winding_fraction * r_th, (1.0 - winding_fraction) * r_th
    c_w = (tau_winding if tau_winding is not None else tau_th / 30.0) / r_wh

    p20 = 3.0 * motor.current_continuous ** 2 * motor.resistance
    x0 = np.array([ambient_c, ambient_c])

    def t63(c_h: float) -> float:
        th = Thermal(r_wh, r_ha, c_w, c_h, ambient_c, winding_max_c)
        a, b = _matrix(th, p20), _forcing(th, p20, 0.0)
        x_ss = np.linalg.solve(a, -b)
        lam, vec = np.linalg.eig(a)
        coef = np.linalg.solve(vec, x0 - x_ss)
        target = ambient_c + 0.63 * (x_ss[0] - ambient_c)
        w, lam = np.real(vec[0] * coef), np.real(lam)  # an RC ladder: real, negative eigenvalues

        def rise(t: float) -> float:  # winding temperature past the 63 % mark at time t
            return x_ss[0] + w[0] * math.exp(lam[0] * t) + w[1] * math.exp(lam[1] * t) - target

        # a passive ladder heated from cold rises monotonically: one root in the bracket
        return float(brentq(rise, 0.0, 50.0 * tau_th, xtol=1e-9 * tau_th, rtol=1e-12))

    lo, hi = 1e-6 * c_w, 1e4 * tau_th / r_ha
    for _ in range(60):  # t63 grows with C_h
        mid = math.sqrt(lo * hi)
        if t63(mid) < tau_th:
            lo = mid
        else:
            hi = mid
    return Thermal(r_wh, r_ha, c_w, math.sqrt(lo * hi), ambient_c, winding_max_c, source)


def _pitch_maps(motor: Motor, th: Thermal, torque: FloatArray, speed: FloatArray, dt: float):
    """Affine maps T_k = Φ_k·T_0 + ψ_k over one pitch sampled every ``dt`` (backward Euler).

    The pitch lasts about a second, far below the winding time constant, so an implicit
    Euler step per 1 ms sample is accurate to well under 0.1 K.
    """
    i = np.abs(current_of_torque(motor, torque))
    p20 = 3.0 * i * i * motor.resistance
    p_h = speed_losses(motor, speed)
    n = len(i)
    # every step's (I − dt·A_k)⁻¹ and forcing at once (the 2×2 _matrix/_forcing, batched)
    a = np.broadcast_to(_matrix(th, 0.0), (n, 2, 2)).copy()
    a[:, 0, 0] += ALPHA_COPPER * p20 / th.c_w
    steps = np.linalg.inv(np.eye(2) - dt * a)
    force = dt * np.stack([p20 * (1.0 - 20.0 * ALPHA_COPPER) / th.c_w, (p_h + th.ambient_c / th.r_ha) / th.c_h], -1)
    # step k: x ↦ M_k·x + M_k·f_k; compose them all by an inclusive prefix scan (Hillis & Steele,
    # "Data parallel algorithms", CACM 29(12), 1986): log2(n) batched products instead of n small ones
    phi, psi = steps.copy(), np.einsum("kij,kj->ki", steps, force)
    d = 1
    while d < n:
        phi_new, psi_new = phi.copy(), psi.copy()
        phi_new[d:] = phi[d:] @ phi[:-d]  # (later ∘ earlier)
        psi_new[d:] = np.einsum("kij,kj->ki", phi[d:], psi[:-d]) + psi[d:]
        phi, psi = phi_new, psi_new
        d *= 2
    phis = np.concatenate([np.eye(2)[None], phi])
    psis = np.concatenate([np.zeros((1, 2)), psi])
    return phis, psis


def _check_series(torque: ArrayLike, speed: ArrayLike, dt: float) -> tuple[FloatArray, FloatArray]:
    t = np.asarray(torque, dtype=float)
    w = np.asarray(speed, dtype=float)
    if t.ndim != 1 or t.shape != w.shape or t.size == 0:
        raise ValueError(f"torque and speed must be 1-D arrays of one length, got {t.shape} and {w.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w))):
        raise ValueError("torque and speed must be finite (NaN or inf in the pitch series)")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be > 0, got {dt!r}")
    return t, w


def _cycle(motor: Motor, th: Thermal, torque, speed, dt: float, period: float):
    """Pitch maps and the idle map for the rest of a cycle of length ``period`` [s]."""
    phis, psis = _pitch_maps(motor, th, torque, speed, dt)
    return (phis, psis, *_rest_map(th, period - dt * len(torque)))


def _rest_map(th: Thermal, rest: float) -> tuple[FloatArray, FloatArray]:
    """Exact map over ``rest`` [s] at zero current: x(t) = x_∞ + e^{A·t}·(x(0) − x_∞), x_∞ = −A⁻¹·b.

    The same map as :func:`_affine_step`, by the eigenvalues of the RC network's A (real and
    negative: A is similar to a symmetric matrix), which is ~100× faster than ``expm`` on the
    long rests of a slow pitch rate.
    """
    lam, vec, vec_inv, x_inf = _rest_modes(th)
    phi = np.real((vec * np.exp(lam * rest)) @ vec_inv)
    return phi, x_inf - phi @ x_inf


@lru_cache(maxsize=64)
def _rest_modes(th: Thermal) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any], NDArray[Any]]:
    """Eigenvalues, eigenvectors (and inverse) of the zero-current A, and its steady state (one per network)."""
    a, b = _matrix(th, 0.0), _forcing(th, 0.0, 0.0)
    lam, vec = np.linalg.eig(a)
    return lam, vec, np.linalg.inv(vec), -np.linalg.solve(a, b)


def _peak_steady(th: Thermal, phis: FloatArray, psis: FloatArray, rest: float) -> float:
    """Hottest winding temperature [°C] of the periodic steady cycle: the pitch's maps, then ``rest`` [s]."""
    phi_i, psi_i = _rest_map(th, rest)
    phi_c, psi_c = phi_i @ phis[-1], phi_i @ psis[-1] + psi_i
    if np.max(np.abs(np.linalg.eigvals(phi_c))) >= 1.0:
        return math.inf  # thermal runaway
    x = np.linalg.solve(np.eye(2) - phi_c, psi_c)
    return float(np.max((phis @ x + psis)[:, 0]))


def sustained_pitch_rate(motor: Motor, th: Thermal, torque: ArrayLike, speed: ArrayLike, dt: float,
                         *, tol: float = 1e-3) -> float:
    """Largest pitches per minute whose periodic steady cycle keeps the winding at or under its limit.

    One cycle is the pitch (motor ``torque`` [N·m] and ``speed`` [rad/s] sampled every ``dt``
    [s]) followed by rest at zero current. The periodic steady state is solved exactly
    (the cycle is an affine map of the node temperatures, copper loss being affine in
    T_w), and the rate found by bisection (the peak rises with the rate). Returns the
    back-to-back rate 60/t_pitch if even that stays under the limit, and 0 if a single
    pitch from ambient already passes it.
    """
    t, w = _check_series(torque, speed, dt)
    t_pitch = dt * len(t)
    limit = th.winding_max_c
    phis, psis = _pitch_maps(motor, th, t, w, dt)  # the pitch is the same at every rate
    if _peak_steady(th, phis, psis, 0.0) <= limit:
        return 60.0 / t_pitch
    if float(np.max((phis @ np.array([th.ambient_c] * 2) + psis)[:, 0])) > limit:
        return 0.0
    lo, hi = 0.0, 60.0 / t_pitch  # rates [1/min]
    while hi - lo > tol * max(hi, 1e-9):
        mid = 0.5 * (lo + hi)
        if mid <= 0 or _peak_steady(th, phis, psis, 60.0 / mid - t_pitch) <= limit:
            lo = mid
        else:
            hi = mid
    return lo


def winding_peak(motor: Motor, th: Thermal, torque: ArrayLike, speed: ArrayLike, dt: float, rate: float) -> float:
    """Hottest winding temperature [°C] of the periodic steady cycle at ``rate`` pitches per minute.

    The cycle of :func:`sustained_pitch_rate` (the pitch's ``torque`` [N·m] and ``speed``
    [rad/s] every ``dt`` [s], then rest at zero current to 60/``rate`` s), its steady state
    solved exactly; ``inf`` on thermal runaway. At the rate :func:`sustained_pitch_rate`
    returns this is at most ``th.winding_max_c``.
    """
    t, w = _check_series(torque, speed, dt)
    if not rate > 0:
        raise ValueError(f"rate must be > 0 pitches per minute, got {rate!r}")
    rest = 60.0 / rate - dt * len(t)
    if rest < -1e-9 * dt * len(t):
        raise ValueError(f"rate {rate:g}/min is faster than back-to-back pitches ({60 / (dt * len(t)):.3g}/min)")
    phis, psis = _pitch_maps(motor, th, t, w, dt)
    return _peak_steady(th, phis, psis, max(rest, 0.0))


def pitches_from_cold(motor: Motor, th: Thermal, torque: ArrayLike, speed: ArrayLike, dt: float,
                      rate: float, *, max_pitches: int = 100_000) -> int | None:
    """Pitches at ``rate`` [1/min] from ambient before the winding passes its limit.

    Returns the number completed within the limit, or ``None`` if ``max_pitches`` stay under.
    """
    t, w = _check_series(torque, speed, dt)
    if not rate > 0:
        raise ValueError(f"rate must be > 0 pitches per minute, got {rate!r}")
    period = 60.0 / rate
    if period < dt * len(t):
        raise ValueError(f"rate {rate:g}/min is faster than back-to-back pitches ({60 / (dt * len(t)):.3g}/min)")
    phis, psis, phi_i, psi_i = _cycle(motor, th, t, w, dt, period)
    x = np.array([th.ambient_c, th.ambient_c])
    for n in range(max_pitches):
        traj = phis @ x + psis
        if np.max(traj[:, 0]) > th.winding_max_c:
            return n
        x = phi_i @ traj[-1] + psi_i
    return None


def campaign_temperature(motor: Motor, th: Thermal, torque: ArrayLike, speed: ArrayLike, dt: float,
                         pitch_times: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Winding temperature over a campaign of pitches starting at ``pitch_times`` [s] (sorted).

    Returns ``(start, peak)``, each shape (n,): the winding temperature [°C] at each pitch's
    start and its hottest point during that pitch, from ambient at t = 0.
    """
    t, w = _check_series(torque, speed, dt)
    times = np.asarray(pitch_times, dtype=float)
    t_pitch = dt * len(t)
    if times.ndim != 1 or np.any(np.diff(times) < t_pitch) or (times.size and times[0] < 0):
        raise ValueError("pitch_times must be non-negative, sorted and at least one pitch duration apart")
    phis, psis = _pitch_maps(motor, th, t, w, dt)
    a0, b0 = _matrix(th, 0.0), _forcing(th, 0.0, 0.0)
    x = np.array([th.ambient_c, th.ambient_c])
    now = 0.0
    start, peak = np.empty(times.size), np.empty(times.size)
    for n, tn in enumerate(times):
        if tn > now:
            phi, psi = _affine_step(a0, b0, tn - now)
            x = phi @ x + psi
        traj = phis @ x + psis
        start[n], peak[n] = x[0], traj[:, 0].max()
        x, now = traj[-1], tn + t_pitch
    return start, peak


def simulate_thermal(motor: Motor, th: Thermal, current: ArrayLike, speed: ArrayLike, dt: float,
                     x0: ArrayLike | None = None) -> FloatArray:
    """Slow reference: explicit RK4 of the two-node network under rms ``current`` samples.

    Returns the node temperatures [°C], shape (n + 1, 2). For tests and plots; the fast paths
    above use exact affine maps.
    """
    i = np.asarray(current, dtype=float)
    p_h = speed_losses(motor, speed) * np.ones_like(i)
    x = np.array([th.ambient_c, th.ambient_c] if x0 is None else x0, dtype=float)
    out = np.empty((i.size + 1, 2))
    out[0] = x

    def f(x: FloatArray, k: int) -> FloatArray:
        p = float(copper_loss(motor, i[k], x[0]))
        q = (x[0] - x[1]) / th.r_wh
        return np.array([(p - q) / th.c_w, (q + p_h[k] - (x[1] - th.ambient_c) / th.r_ha) / th.c_h])

    for k in range(i.size):
        k1 = f(x, k)
        k2 = f(x + 0.5 * dt * k1, k)
        k3 = f(x + 0.5 * dt * k2, k)
        k4 = f(x + dt * k3, k)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = x
    return out


def speed_losses_from_rated_point(motor: Motor, th: Thermal, rated_speed: float, rated_torque: float,
                                  *, eddy_fraction: float = 0.5) -> tuple[float, float]:
    """Estimate (k_h, k_e) of :func:`speed_losses` from the datasheet's rated S1 point.

    At the rated speed the motor runs continuously at the rated torque M_n < M_0: the copper
    loss it gives up is the speed-dependent loss, P_fe(ω_n) = (3·(I0² − I_n²)·R(T_max))·R_total/R_ha
    (housing injection, :class:`Thermal`). One point cannot split hysteresis from eddy
    loss: ``eddy_fraction`` of P_fe(ω_n) is put in the ω² term (an estimate; 0.5 by default).
    """
    if not (rated_speed > 0 and 0 < rated_torque <= motor.torque_continuous * 1.001):
        raise ConfigError(f"motor {motor.name!r}", "rated_torque",
                          f"rated point ({rated_torque!r} N·m at {rated_speed!r} rad/s) must have "
                          f"0 < M_n ≤ M_0 = {motor.torque_continuous:.3g} N·m", "check the datasheet's rated point")
    r_hot = motor.resistance * (1.0 + ALPHA_COPPER * (th.winding_max_c - 20.0))
    i_n = float(current_of_torque(motor, rated_torque))
    i_0 = min(float(np.sqrt((th.winding_max_c - th.ambient_c) / (3.0 * r_hot * th.r_total))), motor.current_peak)
    p_fe = max(3.0 * (i_0 ** 2 - i_n ** 2) * r_hot * th.r_total / th.r_ha, 0.0)
    return (1.0 - eddy_fraction) * p_fe / rated_speed, eddy_fraction * p_fe / rated_speed ** 2


def torque_continuous_available(motor: Motor, drive: Drive, th: Thermal, speed: ArrayLike) -> FloatArray:
    """Continuous (S1) torque [N·m] at ``speed`` [rad/s], shape (...,).

    The current whose steady winding temperature is the limit, with the speed-dependent
    losses heating the housing: 3·I²·R(T_max)·R_total = ΔT_max − R_ha·P_fe(ω); capped by the
    drive's continuous current and by the peak envelope (the continuous curve of a servo
    maker's diagram lies under the peak curve).
    """
    w = np.asarray(speed, dtype=float)
    r_hot = motor.resistance * (1.0 + ALPHA_COPPER * (th.winding_max_c - 20.0))
    room = th.winding_max_c - th.ambient_c - th.r_ha * speed_losses(motor, w)
    i = np.sqrt(np.maximum(room, 0.0) / (3.0 * r_hot * th.r_total))
    i = np.minimum(i, drive.current_continuous)
    return np.minimum(torque_of_current(motor, i), torque_available(motor, drive, w))


# -- gearbox ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Gearbox:
    """A planetary gearbox from its catalogue page (output side unless named input).

    Attributes
    ----------
    name : str
    ratio, efficiency : float
    torque_rated : float
        Nominal output torque T2N [N·m] (at the nominal input speed).
    torque_accel : float
        Maximum acceleration torque T2B [N·m], valid up to ``cycles_rated`` per hour.
    torque_estop : float
        Emergency-stop torque T2Not [N·m] (1000 times in the gearbox's life).
    speed_in_max, speed_in_rated : float
        Maximum and nominal (mean, thermal) input speed n1Max, n1N [rad/s].
    stiffness : float
        Torsional rigidity Ct21 [N·m/rad].
    backlash : float
        Maximum torsional backlash jt [rad].
    axial_force_max : float
        F2AMax [N].
    radial_force_max : float
        F2RMax [N]; 0 when the catalogue gives a tilting moment instead (flange outputs).
    tilting_moment_max : float
        M2KMax [N·m]; 0 when not published.
    cycles_rated : float
        Cycles per hour up to which T2B applies (WITTENSTEIN: 1000/h).
    cycle_factors : tuple of (cycles_per_hour, factor)
        The maker's shock factor table above ``cycles_rated`` (T2B is divided by it);
        empty when not published, and then a faster cycle rate is a failure.
    source : str
    """

    name: str
    ratio: float
    efficiency: float
    torque_rated: float
    torque_accel: float
    torque_estop: float
    speed_in_max: float
    speed_in_rated: float
    stiffness: float
    backlash: float
    axial_force_max: float
    radial_force_max: float = 0.0
    tilting_moment_max: float = 0.0
    cycles_rated: float = 1000.0
    cycle_factors: tuple[tuple[float, float], ...] = field(default_factory=tuple)
    source: str = ""

    def __post_init__(self) -> None:
        src = f"gearbox {self.name!r}"
        _positive(src, self, ("ratio", "efficiency", "torque_rated", "torque_accel", "torque_estop",
                              "speed_in_max", "speed_in_rated", "stiffness", "axial_force_max",
                              "cycles_rated"), "give the catalogue value in SI units")
        for f in ("backlash", "radial_force_max", "tilting_moment_max"):
            v = getattr(self, f)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(src, f, f"must be finite and ≥ 0, got {v!r}", "give 0 if not published")
        if self.efficiency > 1.0:
            raise ConfigError(src, "efficiency", f"{self.efficiency:g} > 1", "give a fraction, e.g. 0.97")
        if self.torque_accel < self.torque_rated:
            raise ConfigError(src, "torque_accel", "below the rated torque T2N", "check T2B against the catalogue")


@dataclass(frozen=True)
class GearboxReport:
    """Margins (allowed / demanded, > 1 is safe) and the names of the limits broken."""

    margins: dict[str, float]
    failures: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.failures


def check_gearbox(gb: Gearbox, torque: ArrayLike, speed: ArrayLike, dt: float, *,
                  axial_force: ArrayLike = 0.0, radial_force: ArrayLike = 0.0,
                  tilting_moment: ArrayLike = 0.0, cycles_per_hour: float = 0.0,
                  estop_torque: float = 0.0) -> GearboxReport:
    """Check one motion against a gearbox's catalogue limits, sample by sample.

    Parameters
    ----------
    torque, speed : array_like, shape (n,)
        Output (joint) torque [N·m] and speed [rad/s] sampled every ``dt`` [s].
    axial_force, radial_force, tilting_moment : array_like, shape (n,) or scalar
        Loads on the output bearing [N], [N], [N·m] (the joint reaction from the dynamics).
    cycles_per_hour : float
        Load cycles per hour (e.g. pitches per hour × torque reversals per pitch).
    estop_torque : float
        Output torque of an emergency stop from the worst state [N·m].

    Returns
    -------
    GearboxReport
        Failures among ``acceleration_torque`` (peak vs T2B with the cycle factor),
        ``cycle_rate`` (faster than the catalogue covers), ``rated_torque`` (speed-weighted
        cubic mean output torque vs T2N, the catalogue sizing rule for life), ``emergency_stop_torque``,
        ``input_speed`` (peak vs n1Max), ``mean_input_speed`` (vs n1N), ``axial_force``,
        ``radial_force``, ``tilting_moment``.
    """
    t = np.abs(np.asarray(torque, dtype=float))
    w = np.abs(np.asarray(speed, dtype=float))
    if t.ndim != 1 or t.shape != w.shape or not (np.all(np.isfinite(t)) and np.all(np.isfinite(w))):
        raise ValueError("torque and speed must be finite 1-D arrays of one length")
    margins: dict[str, float] = {}
    failures: list[str] = []

    def margin(name: str, allowed: float, demand: float) -> None:
        m = math.inf if demand <= 0 else allowed / demand
        margins[name] = m
        if m < 1.0:
            failures.append(name)

    factor = 1.0
    if cycles_per_hour > gb.cycles_rated:
        if gb.cycle_factors:
            c, f = np.array(gb.cycle_factors, dtype=float).T
            factor = float(np.interp(cycles_per_hour, c, f))
        else:
            failures.append("cycle_rate")
            margins["cycle_rate"] = gb.cycles_rated / cycles_per_hour
    margin("acceleration_torque", gb.torque_accel / factor, float(t.max()))
    w_in = w * gb.ratio
    weight = w_in * dt
    t_mean = float((np.sum(t ** 3 * weight) / np.sum(weight)) ** (1.0 / 3.0)) if weight.sum() > 0 else 0.0
    margin("rated_torque", gb.torque_rated, t_mean)
    margin("emergency_stop_torque", gb.torque_estop, abs(estop_torque))
    margin("input_speed", gb.speed_in_max, float(w_in.max()))
    margin("mean_input_speed", gb.speed_in_rated, float(w_in.mean()))
    margin("axial_force", gb.axial_force_max, float(np.max(np.abs(axial_force))))
    for name, allowed, load in (("radial_force", gb.radial_force_max, radial_force),
                                ("tilting_moment", gb.tilting_moment_max, tilting_moment)):
        demand = float(np.max(np.abs(load)))
        if allowed > 0:
            margin(name, allowed, demand)
        elif demand > 0:
            margins[name] = math.nan  # not published: cannot be checked
    return GearboxReport(margins, tuple(failures))

