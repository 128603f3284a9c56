"""A design names catalogue parts: the Arm's motor figures follow from them (pitchbot.arm.drive_train)."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest
import tomli_w

from pitchbot.arm import drives
from pitchbot.arm.design import Arm
from pitchbot.arm.drive_train import catalog
from pitchbot.config import ConfigError
from pitchbot.units import RPM

ARM = Arm.default()
BASE = tomllib.loads(ARM.to_toml())


def load(d):
    return Arm.from_toml_string(tomli_w.dumps(d), source="bad.toml")


def test_default_design_names_real_parts_and_takes_their_figures():
    m1, m2, m3 = ARM.motors
    assert (m2.drive_train.motor_id, m2.drive_train.drive_id, m2.drive_train.gearbox_id) == (
        "am8074_0t", "ax5190", "tp300_i7")
    # Beckhoff AM8000 manual v4.9.1, AM8074-0T at 400 V: M0max = 355 N·m at I0max = 180 A,
    # Nmax = 5000 rpm, J = 180 kg·cm², 55 kg; AX5190 peak 180 A (AX5000 manual v3.2.3 §6.2.4),
    # so the drive does not limit it.
    assert m2.torque_peak == pytest.approx(355.0)
    assert m2.speed_max == pytest.approx(5000 * RPM)
    # TP300 MF i = 7 (Beckhoff AG2400 table): J1 61.2 kg·cm², 60 kg, efficiency 0.95
    assert m2.rotor_inertia == pytest.approx(180e-4 + 61.2e-4)
    assert m2.stator_mass == pytest.approx(55.0 + 60.0)
    assert m2.efficiency == 0.95 and m2.gear_ratio == 7.0
    # continuous: the thermal model at standstill with R_th derived from the S1 rating gives
    # the datasheet's M0 = 92 N·m back (the drive's 90 A does not limit I0 = 49.8 A)
    assert m2.torque_continuous == pytest.approx(92.0, rel=0.01)
    # joint 3 names no gearbox: ratio, efficiency and mass are the design file's
    assert m3.drive_train.gearbox is None and m3.stator_mass == 8.0 and m3.efficiency == 0.95
    assert m3.torque_peak == pytest.approx(37.8)  # AM8044-0J M0max (AX5125 gives 50 A ≥ 40 A)
    assert m1.torque_peak == pytest.approx(74.16)  # AM8062-0L M0max


def test_round_trip_keeps_the_parts():
    again = Arm.from_toml_string(ARM.to_toml())
    assert again == ARM
    assert again.motors[1].drive_train == ARM.motors[1].drive_train


def test_torque_available_is_the_envelope_for_parts_and_the_rectangle_by_hand():
    w = np.array([[0.0, 0.0, 0.0], [100.0, 300.0, 600.0], [700.0, 600.0, 1000.0]])
    t = ARM.torque_available(w)
    assert t.shape == (3, 3)
    assert np.allclose(t[0], ARM.torque_peak_motor)  # standstill: the current limit
    cat = catalog()
    m, d = cat.motors["am8074_0t"].motor, cat.drives["ax5190"]
    assert t[1, 1] == pytest.approx(float(drives.torque_available(m, d, 300.0)))
    assert t[1, 1] < ARM.motors[1].torque_peak  # back-EMF: less than the peak at 2865 rpm
    assert t[2, 1] == 0.0 and t[2, 0] == 0.0 and t[2, 2] == 0.0  # beyond the maximum speeds
    c = ARM.torque_continuous_available(w)
    assert np.all(c <= t + 1e-12) and np.all(c[1] < c[0])

    d2 = copy.deepcopy(BASE)
    m2 = ARM.motors[1]
    d2["motor"]["2"] = {"model": "by hand", "source": "test", "stator_mass": 30.0, "rotor_inertia": 0.012,
                        "gear_ratio": 10.0, "efficiency": 0.95, "torque_continuous": 60.0, "torque_peak": 180.0,
                        "speed_max": 366.0, "viscous": m2.viscous, "coulomb": m2.coulomb}
    hand = load(d2)
    assert hand.motors[1].drive_train is None
    th = hand.torque_available(np.array([[0.0, 0.0, 0.0], [0.0, 366.0, 0.0], [0.0, 367.0, 0.0]]))
    assert th[:, 1].tolist() == [180.0, 180.0, 0.0]  # today's rectangle
    assert hand.torque_continuous_available(np.array([0.0, 200.0, 0.0]))[1] == 60.0


@pytest.mark.parametrize("edit, words", [
    (lambda m: m.update(torque_peak=300.0), ["motor.2.torque_peak", "catalogue part 'am8074_0t'", "remove"]),
    (lambda m: m.update(speed_max=100.0), ["motor.2.speed_max", "remove"]),
    (lambda m: m.update(catalog_motor="am8999"), ["motor.2.catalog_motor", "am8074_0t"]),
    (lambda m: m.update(catalog_drive="ax5125"), ["motor.2.catalog_drive", "current_peak", "180"]),
    (lambda m: m.update(gear_ratio=5.0), ["motor.2.gear_ratio", "tp300_i7", "gear_ratio = 7"]),
    (lambda m: [m.pop(k) for k in ("catalog_gearbox", "bearing_offset", "stator_mass")],
     ["motor.2.stator_mass", "missing"]),
    (lambda m: m.pop("catalog_gearbox"), ["motor.2.bearing_offset", "no catalog_gearbox", "remove bearing_offset"]),
    (lambda m: m.update(efficiency=1.2), ["motor.2.efficiency", "≤ 1"]),
])
def test_bad_part_references_name_the_key_and_the_fix(edit, words):
    d = copy.deepcopy(BASE)
    edit(d["motor"]["2"])
    with pytest.raises(ConfigError) as err:
        load(d)
    msg = str(err.value)
    assert "bad.toml" in msg
    for w in words:
        assert w in msg, (w, msg)


def test_a_weaker_drive_can_be_accepted_explicitly():
    d = copy.deepcopy(BASE)
    d["motor"]["2"].update(catalog_drive="ax5125", allow_weaker_drive=True)
    arm = load(d)
    # AX5125 peak 50 A: T(50 A) on the linear part, kt = 1.85 N·m/A (AM8074-0T)
    assert arm.motors[1].torque_peak == pytest.approx(1.85 * 50.0)
    assert Arm.from_toml_string(arm.to_toml()) == arm


def test_changing_a_rating_makes_the_motor_hand_given():
    """Arm.with_motor (used by pitchbot size) must not keep parts whose ratings it overrides."""
    arm = ARM.with_motor(2, torque_peak=200.0)
    assert arm.motors[1].drive_train is None and arm.motors[1].torque_peak == 200.0
    assert Arm.from_toml_string(arm.to_toml()) == arm
    # another gear ratio keeps motor and drive but not the gearbox (whose ratio it was)
    arm = ARM.with_motor(2, gear_ratio=8.0)
    assert arm.motors[1].drive_train.motor_id == "am8074_0t" and arm.motors[1].drive_train.gearbox is None
    assert Arm.from_toml_string(arm.to_toml()) == arm
    # a mass change keeps all parts
    assert ARM.with_motor(2, stator_mass=90.0).motors[1].drive_train == ARM.motors[1].drive_train


def _inline_design():
    """Motor 2 with the AM8074-0T and AX5190 datasheet figures inline instead of by catalogue key."""
    from importlib import resources

    cat = tomllib.loads((resources.files("pitchbot") / "data" / "drive_catalog.toml").read_text(encoding="utf-8"))
    d = copy.deepcopy(BASE)
    m = d["motor"]["2"]
    del m["catalog_motor"], m["catalog_drive"]
    m["datasheet"] = dict(cat["motor"]["am8074_0t"], source="Beckhoff AM8000 operating instructions v4.9.1, §4.9")
    m["drive"] = dict(cat["drive"]["ax5190"], source="Beckhoff AX5000 system manual v3.2.3, §6.2.4")
    return d


def test_datasheet_figures_inline_give_the_same_motor_as_the_catalogue_key():
    arm = load(_inline_design())
    got, ref = arm.motors[1], ARM.motors[1]
    for k in ("torque_peak", "torque_continuous", "speed_max", "rotor_inertia", "stator_mass", "efficiency"):
        assert getattr(got, k) == pytest.approx(getattr(ref, k)), k
    w = np.linspace(0, 500, 11)
    assert np.allclose(got.drive_train.torque_available(w), ref.drive_train.torque_available(w))
    assert got.drive_train.motor_id == "" and got.drive_train.motor_inline
    assert Arm.from_toml_string(arm.to_toml()) == arm
    assert "[motor.2.datasheet]" in arm.to_toml() and "[motor.2.drive]" in arm.to_toml()


@pytest.mark.parametrize("edit, words", [
    (lambda m: m.update(catalog_motor="am8074_0t"), ["motor.2.catalog_motor", "together with", "keep one"]),
    (lambda m: m["datasheet"].pop("kt"), ["motor.2.datasheet.kt", "missing"]),
    (lambda m: m["datasheet"].update(ke_v_per_krpm=60.0), ["bad.toml", "motor.2.datasheet.ke", "√3·ke", "V/1000 rpm"]),
    (lambda m: m["drive"].update(current_peak=20.0), ["bad.toml", "motor.2.drive.current_peak", "below the continuous"]),
    (lambda m: m["drive"].update(current_peak=95.0), ["bad.toml", "motor.2.drive", "current_peak", "180"]),
])
def test_bad_inline_datasheets_name_the_key(edit, words):
    d = _inline_design()
    edit(d["motor"]["2"])
    with pytest.raises(ConfigError) as err:
        load(d)
    msg = str(err.value)
    for w in words:
        assert w in msg, (w, msg)
