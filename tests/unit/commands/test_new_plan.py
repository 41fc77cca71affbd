"""``sightline new-plan``: a plan.yaml from the command line, checked before it is written."""

from __future__ import annotations

from sightline.cli import main
from sightline.sessions.discovery import discover_plans


def test_new_plan_writes_a_valid_plan(tmp_path):
    folder = tmp_path / "raw" / "site"
    args = [
        "new-plan", str(folder), "--target", "42.48,-71.88,600", "--fixed", "A=42.4803,-71.88",
        "--ring", "20,60", "--resolution", "2", "--duration", "90", "--holding", "tripod",
    ]  # fmt: skip
    assert main(args) == 0
    found = discover_plans(tmp_path / "raw")["site"]
    assert found.ok, found.error
    assert found.spec["conditions"]["holding"] == "tripod"
    assert found.spec["target"]["point"]["alt_m"] == 600
    assert main(args) == 1  # exists: refused without --force
    assert main([*args, "--force"]) == 0


def test_new_plan_refuses_an_invalid_plan(tmp_path, capsys):
    folder = tmp_path / "raw" / "site"
    assert main(["new-plan", str(folder), "--target", "42.48,-71.88", "--ring", "20,60"]) == 1
    assert "free_observers.count" in capsys.readouterr().err
    assert not folder.exists()
    args = ["new-plan", str(folder), "--target", "42.48,-71.88", "--fixed", "A=42.4803,-71.88"]
    assert main([*args, "--ring", "60,20"]) == 1
    assert "region.ring" in capsys.readouterr().err
    assert main([*args, "--box", "1,2,3"]) == 1
    assert "--box" in capsys.readouterr().err
