"""Where the time goes (harness/bench/ablation.py): the plan applies to today's sources, a changed
source or a mislabelled edit is refused, and a real ablation build times and checks what it claims."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness.bench import ablation, bench
from harness.errors import LutaoError
from harness.toolchain.variants import catalog

from .checkout import REPO_ROOT


def _source(bench_variant: str) -> str:
    bv = next(v for v in bench.config()["variant"] if v["name"] == bench_variant)
    return (REPO_ROOT / "hlsl_src" / catalog()[bv["passes"][0]["shader"]].source).read_text()


def test_every_part_of_the_plan_applies_once_and_changes_the_source() -> None:
    cfg = ablation.plan()
    assert {v["name"] for v in cfg["variant"]} >= {"original", "lut-paper", "hbao-fast", "gtao"}
    for v in cfg["variant"]:
        src = _source(v["name"])
        for part in v["part"]:
            assert ablation.edited(src, part["edits"], part["part"]) != src, (v["name"], part["part"])


def test_an_edit_whose_text_is_gone_or_repeated_is_refused() -> None:
    src = "a = reflect(x, n);\nb = reflect(x, n);\n"
    with pytest.raises(LutaoError, match="occurs 0 times"):
        ablation.edited(src, [{"old": "refract(x, n)", "new": "x"}], "t")
    with pytest.raises(LutaoError, match="occurs 2 times"):
        ablation.edited(src, [{"old": "reflect(x, n)", "new": "x"}], "t")


def test_a_plan_naming_an_unknown_or_multi_pass_variant_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "plan.toml"
    head = 'resolution = [8, 8]\nruns = 1\nscene = "crease"\n'
    part = '[[variant.part]]\npart = "x"\nremoved = "y"\nedits = [{old = "a", new = "b"}]\n'
    bad.write_text(head + '[[variant]]\nname = "nope"\n' + part)
    with pytest.raises(LutaoError, match=r"not a variant of bench\.toml"):
        ablation.plan(bad)
    bad.write_text(head + '[[variant]]\nname = "hbao-half"\n' + part)
    with pytest.raises(LutaoError, match="only one-pass"):
        ablation.plan(bad)
    bad.write_text(head + '[[variant]]\nname = "original"\n' + part.replace("removed", "remove"))
    with pytest.raises(LutaoError, match=r"'remove' was unexpected"):
        ablation.plan(bad)
    bad.write_text("[[variant\n")
    with pytest.raises(LutaoError, match=r"plan\.toml"):
        ablation.plan(bad)


def _plan(tmp_path: Path, part: str) -> Path:
    p = tmp_path / "plan.toml"
    p.write_text('resolution = [64, 64]\nruns = 1\nscene = "crease"\n[[variant]]\nname = "original"\n' + part)
    return p


@pytest.mark.usefixtures("gl_ok")
def test_a_rewrite_that_keeps_the_image_is_timed_and_one_that_does_not_is_refused(tmp_path: Path) -> None:
    plan = ablation.plan()
    noise_once = next(p for p in next(v for v in plan["variant"] if v["name"] == "original")["part"]
                      if p.get("same_image"))
    lines = [f'[[variant.part]]\npart = "{noise_once["part"]}"\nremoved = "r"\nsame_image = true\nedits = [']
    lines += [f"  {{ old = {json.dumps(e['old'])}, new = {json.dumps(e['new'])} }}," for e in noise_once["edits"]]
    recs = ablation.run(tmp_path / "out", plan_path=_plan(tmp_path, "\n".join(lines) + "\n]\n"),
                        only_targets=["es300"])
    [r] = recs
    assert r["parts"][0]["max_abs_diff"] <= ablation.SAME_IMAGE_ATOL and r["ms_median"] > 0
    assert (tmp_path / "out" / "ablation.md").read_text().count(noise_once["part"]) == 1
    # One sample of sixteen skipped, declared a rewrite: the image moves and the run refuses it.
    planted = ('[[variant.part]]\npart = "one sample fewer"\nremoved = "r"\nsame_image = true\n'
               'edits = [{ old = "occlusion += fCalcStep * (1.0f - fSmoothStep);", '
               'new = "occlusion += i == 7 ? 0.0 : fCalcStep * (1.0f - fSmoothStep);" }]\n')
    with pytest.raises(LutaoError, match="declared the same image but differs"):
        ablation.run(tmp_path / "out2", plan_path=_plan(tmp_path, planted), only_targets=["es300"])
    assert not (tmp_path / "out2" / "ablation.json").exists()


def test_a_saving_is_resolved_only_beyond_the_rounds_noise() -> None:
    rng = np.random.default_rng(3)
    drift = rng.uniform(80.0, 120.0, 11)                 # the machine's speed, shared by a round
    full = drift + rng.normal(0.0, 1.0, 11)
    med, _, resolved = ablation.saving(full, drift * 0.95 + rng.normal(0.0, 1.0, 11))
    assert resolved and abs(med - 0.05 * np.median(drift)) < 3.0
    assert not ablation.saving(full, drift + rng.normal(0.0, 1.0, 11))[2]
