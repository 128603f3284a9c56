"""How stiff the links' tubes must be for the compliant controller to hold the throw (docs/throw.md,
"How stiff the tubes must be"; tools/tube_sweep.py prints the sweep)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pitchbot.arm.design import Arm
from pitchbot.throwing import throw as th

SHIPPED = Arm.default()  # compliance table present, not enabled, link_modes = true, M55 tubes
#: The ultra-high-modulus tube: M55 unidirectional carbon/epoxy, E₁ = 300 GPa at Vf 60 % (A Composites, Inc.,
#: "Mechanical Properties of Carbon Fiber Composite Materials", product specification reference sheet).
M55 = 3.0e11


def _design(modulus: float | None, link_modes: bool) -> Arm:
    # the shipped design with its compliance enabled, the tubes' modulus replaced (walls and diameters kept:
    # the same tube mass) and the controller told whether the links bend (the design's link_modes)
    c = SHIPPED.compliance
    assert c is not None
    text = SHIPPED.to_toml()
    if modulus is not None:
        text = text.replace(f"modulus = {c.tubes[1].modulus!r}", f"modulus = {modulus!r}")  # type: ignore[union-attr]
    arm = Arm.from_toml_string(text)
    assert arm.compliance is not None
    return arm.with_compliance(enabled=True, link_modes=link_modes)


def test_with_the_links_modes_on_the_controller_is_set_on_the_series_joint():
    bent, stiff = _design(None, True), _design(None, False)
    c = bent.compliance
    assert c is not None
    # closed forms: I = π/64 (D⁴ − (D − 2t)⁴) of the annulus, the clamped tube's tip under a force as a root
    # hinge k_h = 3EI/L over the DH length, and two springs in series k_g k_h/(k_g + k_h)
    k_s = []
    for j, length in ((1, 0.65), (2, 0.75)):
        t = c.tubes[j]
        assert t is not None
        i = math.pi / 64.0 * (t.outer_diameter ** 4 - (t.outer_diameter - 2.0 * t.wall) ** 4)
        k_h = 3.0 * t.modulus * i / length
        k_s.append(c.stiffness[j] * k_h / (c.stiffness[j] + k_h))
    k, _, _ = th.gearbox_inertias(bent)
    np.testing.assert_allclose(k, [c.stiffness[0], *k_s], rtol=1e-12)
    np.testing.assert_allclose(th.windup_stiffness(bent, th.ControllerConfig()), k, rtol=0)  # the wind-up's too
    # with the design's link_modes off (the shipped setting) the controller keeps the gearboxes' stiffness
    np.testing.assert_array_equal(th.gearbox_inertias(stiff)[0], np.asarray(c.stiffness))
    np.testing.assert_array_equal(th.windup_stiffness(stiff, th.ControllerConfig()), np.asarray(c.stiffness))
    # the tubes are the soft springs: the M55 series joint is 14 % (joint 2, TP300 i = 7) and 31 % (joint 3) of
    # the gearbox's stiffness
    assert np.all(np.asarray(k_s) < 0.35 * np.asarray(c.stiffness[1:]))


@pytest.fixture(scope="module")
def m55_plan():
    from pitchbot.field.batter import Batter
    from pitchbot.planning.planner import plan

    # the plan does not depend on the tubes' modulus (it plans the rigid arm, the same masses)
    return plan(_design(M55, True), batter=Batter.default(), target=5, speed_mph=100.0)


def test_an_ultra_high_modulus_tube_at_the_designs_walls_holds_the_throw(m55_plan):
    # docs/throw.md: the M55 tube at the design's walls (2.36× the hinge stiffness, the same tube mass), the
    # controller on the series joint (the design's link_modes = true), the robot alone at 100 mph zone 5:
    # measured (this call, seeded, 1000 throws, the shipped design since it carries the M55 tubes, notch Q 0.7)
    # mean height miss +0.04 in, σ_z 0.547 in, strike rate 1.000, against the gearboxes alone +0.03 in, 0.37 in,
    # 1.000 (test_compliance_control.py): within 0.2 in (with the notch of 0.3: +0.13 in, 0.566 in; alone 0.44 in)
    on = th.throw_batch(m55_plan, 1000, rng=1, plant=th.PlantConfig(compliance=True, link_modes=True)).summary()
    assert on["strike_rate"] == 1.0
    assert abs(on["plate_z_error_in_std"] - 0.547) < 0.05 and abs(on["plate_z_error_in_mean"] - 0.04) < 0.1
    assert on["plate_z_error_in_std"] - 0.37 < 0.2
