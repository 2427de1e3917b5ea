"""The matrix as JUnit XML, for CI systems that show test reports: one testcase per cell."""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from ..files import atomic_write
from .record import CellRecord, Status


def junit_xml(records: list[CellRecord]) -> str:
    failures = sum(r.status.is_failure for r in records)
    skipped = sum(r.status is Status.UNSUPPORTED for r in records)
    lines = ['<?xml version="1.0" encoding="utf-8"?>',
             f'<testsuite name="lutao-matrix" tests="{len(records)}" failures="{failures}" skipped="{skipped}">']
    for r in records:
        t = r.duration_s or 0
        lines.append(f'  <testcase classname="lutao.{r.cell.shader}.{r.cell.target}" name={quoteattr(r.id)} time="{t}">')
        msg = quoteattr(r.explanation or r.status.value)
        if r.status.is_failure:
            lines.append(f'    <failure type="{r.status.value}" message={msg}>{escape(r.log or "")}</failure>')
        elif r.status is Status.UNSUPPORTED:
            lines.append(f"    <skipped message={msg}/>")
        lines.append("  </testcase>")
    lines.append("</testsuite>")
    return "\n".join(lines) + "\n"


def write_junit(records: list[CellRecord], path: Path) -> None:
    atomic_write(path, junit_xml(records))
