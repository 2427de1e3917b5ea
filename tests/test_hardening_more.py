"""The last rows of the bad-input campaign (issue 26, ../shared/bad-inputs-2026-12-19.md): each one
message naming the input and the fix, exit 2 (3 for a missing tool), nothing written."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from harness.stages import artifacts

from .conftest import lutao


def test_resume_with_force_is_refused(tmp_path: Path) -> None:              # NQ10
    r = lutao("matrix", "--quick", "--resume", "--force", "--out", str(tmp_path / "m"))
    assert r.returncode == 2 and "give one of them" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "m").exists()


def test_merge_reads_its_expectations_before_merging(tmp_path: Path) -> None:   # NM08
    (tmp_path / "bad.toml").write_text("this is [ not toml")
    for s in ("s1", "s2"):
        (tmp_path / s).mkdir()
    r = lutao("merge", str(tmp_path / "s1"), str(tmp_path / "s2"), "--out", str(tmp_path / "out"),
              "--expectations", str(tmp_path / "bad.toml"))
    assert r.returncode == 2 and "bad.toml" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "out" / "results.jsonl").exists()


def test_doctor_names_a_vulkan_icd_variable_that_chose_no_driver(tmp_path: Path) -> None:   # ND03
    r = lutao("doctor", env=os.environ | {"VK_ICD_FILENAMES": str(tmp_path / "nonexistent.json")})
    line = next(ln for ln in r.stdout.splitlines() if "Vulkan adapter" in ln)
    assert line.startswith("MISS") and "VK_ICD_FILENAMES" in line and "nonexistent.json" in line, line


def test_a_golden_of_another_size_is_bad_input_before_any_draw(tmp_path: Path) -> None:   # NC21
    (tmp_path / "s.hlsl").write_text("Texture2D T; SamplerState S;\nfloat4 main(float4 p : SV_Position, float2 uv : "
                                     "TEXCOORD0) : SV_Target { return T.Sample(S, uv); }\n")
    img = artifacts.save_png(tmp_path / "in.png", np.random.default_rng(1).random((24, 24, 3)).astype(np.float32))
    golden = artifacts.save_png(tmp_path / "g.png", np.zeros((20, 30, 3), np.float32))
    r = lutao("matrix", "--shader", str(tmp_path / "s.hlsl"), "--input", f"T={img}", "--expect", str(golden),
              "--out", str(tmp_path / "c"), "--runtime", "gl")
    assert r.returncode == 2 and "30x20" in r.stderr and "24x24" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "c" / "results.json").exists()


def test_a_package_file_that_is_a_folder_or_utf16_is_named(tmp_path: Path) -> None:   # NP14, NP19
    (tmp_path / "a" / "lutao.toml").mkdir(parents=True)
    r = lutao("build", "--src", str(tmp_path / "a"), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "lutao.toml is a folder" in r.stderr, r.stderr
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "lutao.toml").write_text('[package]\nname = "b"\n', encoding="utf-16")
    r = lutao("build", "--src", str(tmp_path / "b"), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "this file is UTF-16; save it as UTF-8" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_a_shader_name_alone_is_its_default_variant_in_build_as_in_export(tmp_path: Path) -> None:   # NB29
    r = lutao("build", "--variant", "ssao_lut", "--variant", "fullscreen", "--target", "es300", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "glsl_es").glob("*.frag")) == ["ssao_lut.es300.frag"]


def test_a_stage_that_contradicts_the_entry_point_is_named(tmp_path: Path) -> None:     # NB08
    (tmp_path / "fs.hlsl").write_text("float4 main(float4 p : SV_Position) : SV_Target { return p; }\n")
    r = lutao("build", "--shader", str(tmp_path / "fs.hlsl"), "--stage", "vert", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "writes SV_Target: it is a frag stage; give --stage frag" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_a_package_with_no_fragment_shader_is_refused_before_building(tmp_path: Path) -> None:   # NC40
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "v.hlsl").write_text("float4 main(float3 p : POSITION) : SV_Position { return float4(p, 1); }\n")
    assert lutao("init", str(tmp_path / "pkg")).returncode == 0
    r = lutao("matrix", "--src", str(tmp_path / "pkg"), "--out", str(tmp_path / "o"), "--size", "8x8")
    assert r.returncode == 2 and "has no fragment shader" in r.stderr, r.stderr
    assert not (tmp_path / "o" / "build").exists()
