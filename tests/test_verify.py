"""Requirements verification: the default design passes, an under-powered one names what fails."""

from __future__ import annotations

import base64
import json
import re
from typing import Any

import pytest

from pitchbot import Arm, load_roster
from pitchbot.analysis.verify import REQUIREMENTS, VerifyOptions, mound_check, verify
from pitchbot.field.geometry import MOUND_CENTRE_Y, MOUND_RADIUS
from pitchbot.report.analysis import format_matrix
from pitchbot.report.html import verification_html, write_report


@pytest.fixture(scope="module")
def roster() -> dict[str, Any]:
    return load_roster()


@pytest.fixture(scope="module")
def default_matrix(roster: dict[str, Any]) -> Any:
    # reduced matrix for CI (the full roster × 9 zones × 3 speeds runs in the benchmark / CLI):
    # the shortest and the tallest batter of either hand, corner and middle zones, both speed ends
    sub = {k: roster[k] for k in ("short_l", "tall_r")}
    return verify(Arm.default(), roster=sub, zones=(1, 5, 9), speeds=(80.0, 100.0), options=VerifyOptions(n=100))


@pytest.fixture(scope="module")
def weak_matrix(roster: dict[str, Any]) -> Any:
    # motor 2 peak torque 355 → 170 N·m: the planner (10 % margin) throws 80 mph but not 100 mph
    # (planner's figures for the AM8074-0T at i = 7 with the spin device, hand-given rectangles: 80 mph
    # does not plan with a 140 N·m peak and does with 160; 100 mph asks 180 N·m of a 170 N·m motor)
    weak = Arm.default().with_motor(2, torque_peak=170.0)
    return verify(weak, roster={"typical_r": roster["typical_r"]}, zones=(1,), speeds=(80.0, 100.0),
                  options=VerifyOptions(n=50))


def test_default_design_meets_every_requirement(default_matrix: Any) -> None:
    m = default_matrix
    assert len(m.rows) == 2 * 3 * 2
    assert m.passed, format_matrix(m, failures_only=True)
    for rid in REQUIREMENTS:
        q = m.requirement(rid)
        assert q["passed"] and q["failed"] == 0 and q["worst_margin"] > 0
    for r in m.rows:
        # R3: the planned release speed is the requested one; R2: Monte Carlo strike rate above 0.9
        assert abs(r.release_speed_mph - r.speed_mph) <= 0.5
        assert r.strike_rate >= 0.9 and r.strike_interval[0] <= r.strike_rate <= r.strike_interval[1]
        assert len(r.plate) == 100
    lm = m.limit_margins()
    # every limit holds on the 1 kHz re-check (the planner's guarantee), and the worst margins are those
    # of the rows
    assert min(lm["torque"]) > 0 and min(lm["speed"]) > 0
    assert min(lm["torque"]) == min(min(r.torque_margin) for r in m.rows)


def test_under_powered_design_names_requirement_and_limit(weak_matrix: Any) -> None:
    m = weak_matrix
    assert not m.passed
    slow, fast = sorted(m.rows, key=lambda r: r.speed_mph)
    assert slow.passed, format_matrix(m)
    assert fast.failed_requirements == ["R1", "R2", "R3", "R4", "R5"]  # not thrown: nothing is met (R4, R5: issue 10)
    # the weakened motor is named: as the closest-to-feasible limit, or among the other release poses tried
    assert fast.limit == "motor torque"
    r3 = m.requirement("R3")
    assert r3["failed"] == 1 and "joint 2 motor torque" in r3["failures"][0]
    assert "not thrown (see R3)" in m.requirement("R2")["failures"][0]
    assert sum(m.limits_hit().values()) == 1 and "motor torque" in next(iter(m.limits_hit()))
    text = format_matrix(m)
    assert "VERDICT: FAIL" in text and "joint 2 motor torque" in text


def test_json_is_plain(weak_matrix: Any) -> None:
    d = weak_matrix.to_dict()
    text = json.dumps(d, allow_nan=False)  # NaN margins of the unplanned pitch become null
    assert json.loads(text)["format"] == "pitchbot-verification/1"
    assert [r["passed"] for r in d["rows"]] == [True, False]


def test_mound_check() -> None:
    # at the mound's centre (59 ft) the surface is 9 in up (OBR 2.01: 10 in at 60 ft, falling 1 in per ft)
    ok = mound_check((0.0, MOUND_CENTRE_Y, 2.0), 0.037, 1.0)
    assert ok.passed and ok.margin == pytest.approx(min(MOUND_RADIUS, 2.0 - 9 * 0.0254 - 0.037))
    off = mound_check((MOUND_RADIUS + 0.5, MOUND_CENTRE_Y, 1.5), 0.037, 1.0)
    assert not off.passed and off.margin == pytest.approx(-0.5)
    short = mound_check((0.0, MOUND_CENTRE_Y - 1.0, 1.8), 0.037, 0.98)
    assert not short.passed and "never reach the plate" in short.note


def test_html_report_is_self_contained(default_matrix: Any, weak_matrix: Any, tmp_path: Any) -> None:
    page = verification_html(weak_matrix)
    # no external resources: every src/href is inline data
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:)""", page)
    assert "http://" not in page and "https://" not in page
    imgs = re.findall(r"data:image/png;base64,([A-Za-z0-9+/=]+)", page)
    assert imgs and all(base64.b64decode(b)[:8] == b"\x89PNG\r\n\x1a\n" for b in imgs)
    assert page.count('<tr data-pass="') == len(weak_matrix.rows)
    assert "REQUIREMENTS NOT MET" in page and "joint 2 motor torque" in page
    out = write_report(tmp_path / "report.html", verification_html(default_matrix))
    assert "ALL REQUIREMENTS MET" in out.read_text(encoding="utf-8")


def test_html_report_header_names_the_design_and_the_matrix(default_matrix: Any) -> None:
    import hashlib

    from pitchbot import __version__

    page = verification_html(default_matrix, arm=Arm.default(), design_file="my_arm.toml")
    facts = dict(re.findall(r"<tr><th>(.*?)</th><td>(.*?)</td></tr>", page.split("<h2>")[0]))
    digest = hashlib.sha256(Arm.default().to_toml().encode()).hexdigest()[:12]   # the canonical text's SHA-256
    assert facts["design"].endswith(f"my_arm.toml, sha256 {digest}")
    # the matrix's own rows: which batters, zones and speeds were verified
    assert facts["batters"] == ", ".join(default_matrix.batters)
    assert facts["zones"] == ", ".join(str(z) for z in sorted({r.zone for r in default_matrix.rows}))
    assert facts["speeds"] == ", ".join(f"{v:g}" for v in sorted({r.speed_mph for r in default_matrix.rows})) + " mph"
    assert facts["pitchbot"] == __version__ and re.fullmatch(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", facts["date"])


def test_bad_requests(roster: dict[str, Any]) -> None:
    with pytest.raises(ValueError, match="zones"):
        verify(Arm.default(), roster={"t": roster["typical_r"]}, zones=(11,))
    with pytest.raises(ValueError, match="n must be"):
        VerifyOptions(n=1)


def test_progress_counts_every_pitch(roster: dict[str, Any]) -> None:
    calls: list[tuple[int, int]] = []
    m = verify(Arm.default(), roster={"t": roster["typical_l"]}, zones=(5, 6), speeds=(90.0,),
               options=VerifyOptions(n=0), progress=lambda d, t: calls.append((d, t)))
    assert calls == [(1, 2), (2, 2)]
    # without Monte Carlo, R2 rests on the predicted zone alone
    assert m.passed and all(r.strike_rate is None for r in m.rows)


def test_verify_states_the_release_jitter_budget() -> None:
    # issue 11: verify states the budget and whether the design's mechanism meets it
    # (100 mph zone 5: measured 31 µs for 0.5 in with the predicting trigger, 400 throws, seed 0,
    # tools/throw_figures.py --only triggers; the electromagnet has 20 µs)
    sub = {"typical_r": load_roster()["typical_r"]}
    m = verify(Arm.default(), roster=sub, zones=(5,), speeds=(100.0,),
               options=VerifyOptions(n=100, release_sigma_in=0.5))
    (b,) = m.release_budget
    assert b["trigger"] == "predict" and b["mechanism"] == "electromagnet"
    assert 15e-6 < b["budget_s"] < 45e-6 and b["meets"] == (b["mechanism_jitter_s"] <= b["budget_s"])
    assert "Release budget at 100 mph, zone 5" in format_matrix(m)
