"""The report: built from results alone, logs escaped, a missing run is a clear error."""

from __future__ import annotations

from pathlib import Path

from harness.matrix.cells import Cell
from harness.matrix.profiles import profiles_for, shippable
from harness.matrix.record import CellRecord, Status, dumps
from harness.report import md_table, render

from .conftest import lutao


def _rec(variant: str = "mediump", target: str = "es100", status: Status = Status.PASS,
         verdict: str | None = "faithful", **kw) -> CellRecord:
    cell = Cell("ssao_lut", variant, target, "paper", "rgba8", "nearest", False, "crease", (96, 96))
    return CellRecord.of(cell, status, verdict=verdict, profile=profiles_for(cell), **kw)


def test_report_escapes_logs_and_colours_statuses(tmp_path: Path) -> None:
    (tmp_path / "matrix").mkdir()
    recs = [_rec(), _rec(target="es300", status=Status.COMPILE_ERROR, verdict=None,
                         explanation="driver said <b>no</b>", log="<script>alert(1)</script>")]
    (tmp_path / "matrix" / "results.jsonl").write_text("".join(dumps(r) + "\n" for r in recs))
    page, summary = render(tmp_path)
    text = page.read_text()
    assert "<script>alert(1)</script>" not in text and "&lt;script&gt;" in text
    assert "#f4b183" in text                                # compile_error's colour
    assert "compile_error -- driver said <b>no</b>" in summary.read_text()


def test_mediump_profile_needs_a_binary16_cell_to_judge_by() -> None:
    row = shippable([_rec()])["mali400"][0]
    assert row.shippable is False and "no binary16-emulating cell" in row.note
    emu = _rec("mediump_fp16emu", "es300")
    assert shippable([_rec(), emu])["mali400"][0].shippable is True
    broken = _rec("mediump_fp16emu", "es300", verdict="broken")
    assert shippable([_rec(), broken])["mali400"][0].shippable is False


def test_emulating_builds_judge_but_do_not_ship() -> None:
    emu = _rec("mediump_fp16emu", "es300")
    assert emu.profile == []
    assert all(r.cell != emu.id for rows in shippable([emu]).values() for r in rows)


def test_markdown_tables_become_html() -> None:
    assert md_table(["| a | b |", "|---|---|", "| 1 | <2> |"]) == \
        "<table><tr><th>a</th><th>b</th></tr>\n<tr><td>1</td><td>&lt;2&gt;</td></tr></table>"


def test_report_without_results_is_a_clear_error(tmp_path: Path) -> None:
    res = lutao("report", "--out", str(tmp_path))
    assert res.returncode == 2 and "run `lutao matrix` first" in res.stderr and "Traceback" not in res.stderr


def test_where_the_time_goes_reaches_both_reports(tmp_path: Path) -> None:
    from harness.bench.ablation import markdown
    (tmp_path / "matrix").mkdir()
    (tmp_path / "matrix" / "results.jsonl").write_text(dumps(_rec()) + "\n")
    part = {"part": "reflect", "removed": "reflect <gone>", "ms_median": 8.0, "saved_ms": 2.0, "saved_se_ms": 0.1,
            "resolved": True, "saved_share": 0.2}
    rec = {"variant": "original", "target": "es300", "runtime": "gl", "renderer": "llvmpipe", "resolution": [8, 8],
           "scene": "crease", "ms_median": 10.0, "floor_fetch_ms": 4.0, "floor_empty_ms": 1.0,
           "fetch_floor_ratio": 2.5, "parts": [part], "sum_saved_ms": 2.0}
    (tmp_path / "ablation.md").write_text("\n".join(markdown([rec])) + "\n")
    page, summary = render(tmp_path)
    html = page.read_text()
    assert "<h2>Where the time goes</h2>" in html and "reflect: reflect &lt;gone&gt;" in html
    assert "<td>+2.0 +- 0.1</td>" in html
    assert "| original (es300) | 10.0 | 2.50 (4.0 ms) | 10.0 | reflect: reflect <gone> |" in summary.read_text()
