"""The bill of materials: rows are well formed, totals add up, the robot costs the paper's 354 EUR."""

import csv
import math

import pytest

from realant_edu.parts import bom
from realant_edu.parts.paths import BOM_CSV

PAPER_ROBOT_TOTAL_EUR = 354  # the paper's Table I, robot group


@pytest.fixture(scope="module")
def items():
    return bom.load_bom()


def test_robot_costs_the_papers_total(items):
    t = bom.totals(items)
    assert t[("robot", "EUR")]["paper"] == pytest.approx(PAPER_ROBOT_TOTAL_EUR)
    assert t[("robot", "EUR")]["total"] == pytest.approx(PAPER_ROBOT_TOTAL_EUR)  # no unlisted extras priced in


def test_totals_equal_the_sum_of_the_table(items):
    with BOM_CSV.open(newline="") as f:
        rows = list(csv.DictReader(f))
    by_group = {}
    for r in rows:
        if r["price_basis"] != "included":
            key = (r["group"], r["currency"])
            by_group[key] = by_group.get(key, 0.0) + int(r["quantity"]) * float(r["unit_price"])
    t = bom.totals(items)
    assert set(t) == set(by_group)
    for key, value in by_group.items():
        assert t[key]["total"] == pytest.approx(value)
        assert t[key]["paper"] + t[key]["estimate"] == pytest.approx(value)


def test_groups_hold_the_papers_parts(items):
    names = {g: {i.item for i in items if i.group == g} for g in bom.GROUPS}
    assert any("AX-12A" in n for n in names["robot"])
    servo = next(i for i in items if "AX-12A" in i.item)
    assert servo.quantity == 8 and servo.unit_price == 40
    for part in ("Logitech Brio", "tags"):
        assert any(part in n for n in names["tracking"]), part
    for part in ("HC-06", "4S 3.3 Ah", "LM2596", "buzzer"):
        assert any(part in n for n in names["wireless"]), part
    assert any("12 V lab power supply" in n for n in names["bench"])
    # the paper's tracking and wireless prices
    t = bom.totals(items)
    assert t[("tracking", "EUR")]["paper"] == pytest.approx(251)
    assert t[("wireless", "EUR")]["paper"] == pytest.approx(44)


def test_mechanical_parts_the_original_leaves_unlisted(items):
    screws = [i for i in items if i.part_of == "Screws and cables"]
    assert sum(i.quantity for i in screws if "bolt" in i.item) >= 32 + 16 + 4
    assert any("3-pin" in i.item and i.quantity == 8 for i in screws)
    printed = [i for i in items if i.part_of == "3D printed parts (full set)"]
    assert {i.item: i.quantity for i in printed}["leg"] == 4
    assert all(i.unit_price is None for i in screws + printed)
    assert all(i.price_basis in bom.BASES for i in items)
    assert all(math.isfinite(i.total) and i.total >= 0 for i in items)


def test_bad_rows_are_named(tmp_path):
    text = BOM_CSV.read_text().replace("robot,Dynamixel AX-12A servo,8,40", "robot,Dynamixel AX-12A servo,eight,40")
    bad = tmp_path / "bom.csv"
    bad.write_text(text)
    with pytest.raises(bom.BomError, match="row 2: quantity 'eight'"):
        bom.load_bom(bad)
    bad.write_text(BOM_CSV.read_text().replace(",included,Screws and cables,", ",included,Screws,", 1))
    with pytest.raises(bom.BomError, match="part_of 'Screws'"):
        bom.load_bom(bad)


def test_cli_prints_group_totals(capsys):
    from realant_edu.cli import main

    assert main(["bom", "--totals"]) == 0
    out = capsys.readouterr().out
    robot_line = next(line for line in out.splitlines() if line.startswith("robot"))
    assert robot_line.split() == ["robot", "EUR", "354", "0", "354"]
    assert main(["bom", "--csv", "/nonexistent/bom.csv"]) == 2
