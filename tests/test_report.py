"""The report: built from results alone, logs escaped, a missing run is a clear error."""

from __future__ import annotations

import json
from pathlib import Path

from harness.report import md_table, render, shippable

from .conftest import lutao


def _rec(**kw) -> dict:
    base = {"cell": "ssao_lut.default.es100.paper.rgba8.nearest.straight.crease.96x96", "shader": "ssao_lut",
            "variant": "default", "target": "es100", "precision": "mediump", "lut_encoding": "paper",
            "lut_format": "rgba8", "lut_filter": "nearest", "premultiplied": False, "scene": "crease",
            "resolution": [96, 96], "status": "pass", "verdict": "faithful", "metrics": {}, "images": {}}
    return base | kw


def test_report_escapes_logs_and_colours_statuses(tmp_path: Path) -> None:
    (tmp_path / "matrix").mkdir()
    recs = [_rec(), _rec(cell="x.es300", target="es300", status="compile_error", verdict=None,
                          explanation="driver said <b>no</b>", log="<script>alert(1)</script>")]
    (tmp_path / "matrix" / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    page, summary = render(tmp_path)
    text = page.read_text()
    assert "<script>alert(1)</script>" not in text and "&lt;script&gt;" in text
    assert "#f4b183" in text                                # compile_error's colour
    assert "compile_error -- driver said <b>no</b>" in summary.read_text()


def test_mediump_profile_needs_a_binary16_cell_to_judge_by() -> None:
    ship = shippable([_rec()])
    row = ship["mali400"][0]
    assert row["shippable"] is False and "no binary16-emulating cell" in row["note"]
    emu = _rec(cell="emu", target="es300", variant="mediump_fp16emu", precision="mediump-fp16emu", verdict="faithful")
    assert shippable([_rec(), emu])["mali400"][0]["shippable"] is True
    broken = dict(emu, verdict="broken")
    assert shippable([_rec(), broken])["mali400"][0]["shippable"] is False


def test_markdown_tables_become_html() -> None:
    assert md_table(["| a | b |", "|---|---|", "| 1 | <2> |"]) == \
        "<table><tr><th>a</th><th>b</th></tr>\n<tr><td>1</td><td>&lt;2&gt;</td></tr></table>"


def test_report_without_results_is_a_clear_error(tmp_path: Path) -> None:
    res = lutao("report", "--out", str(tmp_path))
    assert res.returncode == 2 and "run `lutao matrix` first" in res.stderr and "Traceback" not in res.stderr
