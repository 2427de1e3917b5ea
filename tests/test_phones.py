"""The phone compilers' cost: parsers on text whose counts are known by construction, the real lima and
ir3 compilers on small hand-written shaders, and `lutao cost` as a user runs it."""

from __future__ import annotations

import json
import os
import textwrap
from pathlib import Path

import pytest

from harness.errors import CompileError
from harness.phones import compilers, disasm, model

from .conftest import lutao, require


@pytest.fixture(scope="module")
def mesa_tools() -> None:
    require(lambda: (compilers.executable("lima_compiler"), compilers.executable("ir3_compiler")),
            "Mesa's phone compilers (scripts/mesa_tools/build.sh)")


# ---- parsers on text written by hand ----------------------------------------------------------

IR3_HEADER = "; FRAG: NIR compiler\n; num_ubos: 0\n@in(r0.x)\tin0 (wrmask=0x3)\n"


def _ir3(body: str, instr: int, loops: int = 0) -> str:
    return (IR3_HEADER + textwrap.dedent(body) +
            f"; FRAG prog 0/0: {instr} instr, 0 nops, 0 non-nops, 0 mov, 0 cov, 0 dwords\n"
            "; FRAG prog 0/0: 1 last-baryf, 0 half, 3 full, 1 constlen\n"
            f"; FRAG prog 0/0: 0 sstall, 0 (ss), 0 systall, 0 (sy), {loops} loops\n")


def test_ir3_straight_line_counts_repeats_and_fetches() -> None:
    text = _ir3("""\
        bary.f r0.z, 0, r0.x
        bary.f (ei)r0.w, 1, r0.x
        sam (f32)(xyzw)r1.x, r0.z, s#0, t#0
        (rpt2)nop
        (sy)add.f r2.x, r1.x, r1.y
        sam (f32)(xyzw)r1.x, r2.x, s#1, t#1
        end
        nop
        """, instr=9)
    c = disasm.parse_ir3(text)
    # 7 instructions up to `end`, the (rpt2)nop issuing three times; the nop after `end` pads the binary.
    assert (c.instructions, c.dynamic_instructions) == (9, 9)
    assert (c.texture_fetches, c.dependent_fetches, c.loops) == (2, 1, 0)
    assert c.registers == 3


def test_ir3_loop_multiplies_its_body_by_the_trip_count() -> None:
    # for (i = -8; i < 8; i++) { fetch }: 16 trips; the header (cmps + br) runs 17 times.
    text = _ir3("""\
        bary.f r0.z, 0, r0.x
        mov.u32u32 r2.x, 0xfffffff8
        l2:
        (jp)cmps.s.ge p0.x, r2.x, 8
        br p0.x, #l7
        sam (f32)(xyzw)r1.x, r0.z, s#0, t#0
        add.u r2.x, r2.x, 1
        jump #l2
        l7:
        end
        """, instr=8, loops=1)
    c = disasm.parse_ir3(text)
    assert c.trip_counts == [16]
    assert c.dynamic_texture_fetches == 16
    assert c.dynamic_instructions == 2 + 17 * 2 + 16 * 3 + 1


def test_ir3_loop_whose_counter_is_rewritten_has_no_dynamic_count() -> None:
    text = _ir3("""\
        mov.u32u32 r2.x, 0
        l2:
        (jp)cmps.s.ge p0.x, r2.x, 8
        br p0.x, #l7
        add.u r2.x, r2.x, 1
        mov.u32u32 r2.x, r0.w
        jump #l2
        l7:
        end
        """, instr=7, loops=1)
    c = disasm.parse_ir3(text)
    assert c.loops == 1 and c.dynamic_instructions is None and "trip count" in c.note


def test_ir3_parser_rejects_output_it_cannot_read() -> None:
    with pytest.raises(disasm.DisasmError, match="statistics"):
        disasm.parse_ir3(IR3_HEADER + "mov.u32u32 r0.x, 0\nend\n")
    with pytest.raises(disasm.DisasmError, match="say 9 instructions"):
        disasm.parse_ir3(_ir3("mov.u32u32 r0.x, 0\nend\n", instr=9))


LIMA = """\
========ppir codegen========
001 (@     0): 02300685 31183c20
load.v ^discard.xy 3.xy, texld 0, mov.v1 $0 ^texture
002 (@     2): 02300685 31183c20
load.v ^discard. $0.xyxx, texld 1, mov.v1 $1 ^texture
000 (@     4): 00001023 10000e40
mov.v1 $1 $0, stop
"""


def test_lima_counts_words_fetches_and_dependent_fetches() -> None:
    c = disasm.parse_lima(LIMA, "SHADER-DB: MESA_SHADER_FRAGMENT shader: 3 inst, 0 loops, 1:2 spills:fills\n")
    assert (c.instructions, c.texture_fetches, c.dependent_fetches) == (3, 2, 1)
    assert (c.registers, c.spills, c.fills, c.dynamic_instructions) == (2, 1, 2, 3)


def test_lima_parser_rejects_a_count_that_disagrees_with_the_compiler() -> None:
    with pytest.raises(disasm.DisasmError, match="says 4 instructions"):
        disasm.parse_lima(LIMA, "SHADER-DB: MESA_SHADER_FRAGMENT shader: 4 inst, 0 loops, 0:0 spills:fills\n")
    with pytest.raises(disasm.DisasmError, match="ppir codegen"):
        disasm.parse_lima("NIR only", "")


# ---- the real compilers on shaders whose cost is known by construction -------------------------

ES100_VERT = """#version 100
attribute vec2 pos;
varying highp vec2 uv;
void main() { uv = pos * 0.5 + 0.5; gl_Position = vec4(pos, 0.0, 1.0); }
"""
# One fetch from the varying, one whose coordinates come from the first: 2 fetches, 1 dependent.
ES100_FRAG = """#version 100
precision mediump float;
uniform sampler2D a;
uniform sampler2D b;
varying highp vec2 uv;
void main() { vec4 t = texture2D(a, uv); gl_FragColor = texture2D(b, t.xy) + t; }
"""
ES300_VERT = """#version 300 es
in vec2 pos;
out highp vec2 uv;
void main() { uv = pos * 0.5 + 0.5; gl_Position = vec4(pos, 0.0, 1.0); }
"""
# A loop too long to unroll: 100 trips of one fetch each.
ES300_LOOP = """#version 300 es
precision highp float;
uniform sampler2D a;
uniform vec2 step_uv;
in highp vec2 uv;
out vec4 color;
void main() {
    vec4 acc = vec4(0.0);
    for (int i = 0; i < 100; i++) { acc += texture(a, uv + float(i) * step_uv); }
    color = acc;
}
"""


def _write(tmp: Path, name: str, text: str) -> Path:
    (tmp / name).write_text(text)
    return tmp / name


def test_lima_on_a_shader_with_two_fetches(mesa_tools: None, tmp_path: Path) -> None:
    c = compilers.lima(_write(tmp_path, "two.frag", ES100_FRAG)).cost
    assert (c.texture_fetches, c.dependent_fetches, c.loops) == (2, 1, 0)
    # Each PP instruction word holds at most one texture fetch.
    assert c.instructions >= 2 and c.dynamic_instructions == c.instructions


def test_ir3_on_a_shader_with_two_fetches(mesa_tools: None, tmp_path: Path) -> None:
    c = compilers.ir3(_write(tmp_path, "v.vert", ES100_VERT), _write(tmp_path, "two.frag", ES100_FRAG), "330").cost
    assert (c.texture_fetches, c.dependent_fetches, c.loops) == (2, 1, 0)


def test_ir3_loop_trip_count_from_the_disassembly(mesa_tools: None, tmp_path: Path) -> None:
    c = compilers.ir3(_write(tmp_path, "v.vert", ES300_VERT), _write(tmp_path, "loop.frag", ES300_LOOP), "330").cost
    assert (c.loops, c.trip_counts, c.texture_fetches) == (1, [100], 1)
    assert c.dynamic_texture_fetches == 100
    assert c.dynamic_instructions > 100 * 2


def test_a_shader_that_does_not_compile_names_the_file(mesa_tools: None, tmp_path: Path) -> None:
    bad = _write(tmp_path, "bad.frag", ES100_FRAG.replace("gl_FragColor =", "gl_FragColor = undefined_name +"))
    with pytest.raises(CompileError, match=r"bad\.frag"):
        compilers.lima(bad)
    with pytest.raises(CompileError, match=r"bad\.frag"):
        compilers.ir3(_write(tmp_path, "v.vert", ES100_VERT), bad, "330")


# ---- `lutao cost` as a user runs it -------------------------------------------------------------

def test_cost_rows_for_the_original_and_the_paper_lut(mesa_tools: None, tmp_path: Path) -> None:
    res = lutao("cost", "--out", str(tmp_path), "--program", "ssao_reflect", "--program", "ssao_lut")
    assert res.returncode == 0, res.stderr
    rows = json.loads((tmp_path / "cost.json").read_text())["rows"]
    got = {(r["variant"], r["target"], r["compiler"]): r for r in rows}
    assert set(got) == {(v, t, c) for v in ("ssao_reflect", "ssao_lut")
                        for t, c in (("es100", "lima"), ("es100", "ir3"), ("es300", "ir3"))}
    for (v, _, _), r in got.items():
        assert r["instructions"] > 0 and (tmp_path / r["disassembly"]).is_file()
        # What the code implies per pixel: the centre G-buffer fetch, then per sample of 16 either one
        # G-buffer fetch (original, plus one loop-invariant noise fetch) or a LUT and a G-buffer fetch.
        assert r["dynamic_texture_fetches"] == (18 if v == "ssao_reflect" else 33)
    assert got[("ssao_lut", "es300", "ir3")]["trip_counts"] == [16]


def test_cost_without_the_tools_says_how_to_build_them(tmp_path: Path) -> None:
    env = os.environ | {"LUTAO_MESA_TOOLS": str(tmp_path / "nowhere")}
    res = lutao("cost", "--out", str(tmp_path / "out"), env=env)
    assert res.returncode == 3 and "scripts/mesa_tools/build.sh" in res.stderr and "Traceback" not in res.stderr


def test_cost_of_an_unknown_program_is_one_message(mesa_tools: None, tmp_path: Path) -> None:
    res = lutao("cost", "--out", str(tmp_path), "--program", "ssao_nothing")
    assert res.returncode == 2 and "no program matched" in res.stderr and "Traceback" not in res.stderr


def test_paper_figures_imply_an_original_under_five_fps() -> None:
    for phone in ("note2", "note3"):
        lo, hi = model.paper(phone).original_fps()
        assert 0 < lo < hi < 6


def test_model_is_pixels_times_cycles_over_lanes_times_clock() -> None:
    note2 = next(p for p in model.phones() if p.name == "note2")
    # 1280 x 720 pixels x 400 cycles on 4 PP cores at 533 MHz.
    assert model.pass_ms(note2, 400.0) == pytest.approx(1280 * 720 * 400 / (4 * 533e6) * 1e3)
    assert model.pass_ms(note2, 400.0, 0.25) == pytest.approx(model.pass_ms(note2, 100.0))
    note3 = next(p for p in model.phones() if p.name == "note3")
    # Few ALU slots but many fetches: the texture units bound the pass (128 lanes share 8 TMUs).
    assert model.cycles_per_pixel(note3, 10, 33) == pytest.approx(33 * 128 / 8)


def _bench_rows(original: float, lut: float) -> list[dict]:
    def cols(cyc: float) -> dict:
        return {f"{p.name} {t}": {"ms": model.pass_ms(p, cyc), "fps": 1000 / model.pass_ms(p, cyc),
                                  "cycles_per_pixel": cyc} for p in model.phones() for t in p.targets}
    return [{"variant": "original", "ms_median": 1.0, "phones": cols(original)},
            {"variant": "lut-paper", "ms_median": 1.0, "phones": cols(lut)}]


def test_phone_claim_rows_follow_the_compilers_counts() -> None:
    from harness.bench.chart import _phones
    lines, data = _phones(_bench_rows(original=400, lut=100))
    assert len(lines) == 2 and all(d["verdict"].startswith("holds") for d in data)
    lines, data = _phones(_bench_rows(original=400, lut=640))
    assert all(d["verdict"].startswith("does not hold") for d in data)
    assert data[0]["ratios"]["es100"] == pytest.approx(400 / 640)
    assert _phones([{"variant": "original", "ms_median": 1.0, "phones": {}}]) == ([], [])


def test_a_program_a_compiler_cannot_take_is_a_row_with_the_reason(mesa_tools: None, tmp_path: Path) -> None:
    # Mesa's lima PP back end has no flrp (gtao's lerp); ir3 compiles it.
    res = lutao("cost", "--out", str(tmp_path), "--program", "gtao")
    assert res.returncode == 0, res.stderr
    rows = json.loads((tmp_path / "cost.json").read_text())["rows"]
    lima = [r for r in rows if r["compiler"] == "lima"]
    assert lima and all("error" in r and "flrp" in r["error"] for r in lima)
    assert all("error" not in r and r["instructions"] > 0 for r in rows if r["compiler"] == "ir3")


PAIR = """float4x4 _MVP;
float4 _Tint;
Texture2D _MainTex;
SamplerState sampler_MainTex;
struct VSIn { float3 pos : POSITION; float2 uv : TEXCOORD0; };
struct VSOut { float4 pos : SV_Position; float2 uv : TEXCOORD0; };
VSOut VSMain(VSIn v) { VSOut o; o.pos = mul(_MVP, float4(v.pos, 1.0)); o.uv = v.uv; return o; }
float4 PSMain(VSOut i) : SV_Target { return _MainTex.Sample(sampler_MainTex, i.uv) * _Tint; }
"""
BLUR = """Texture2D Src;
SamplerState LinearClamp;
cbuffer P { float2 Texel; };
float4 main(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float4 acc = 0;
    [unroll] for (int i = -4; i <= 4; i++)
        acc += Src.Sample(LinearClamp, uv + float2(i, 0) * Texel);
    return acc / 9.0;
}
"""


def test_cost_of_a_users_own_build(mesa_tools: None, tmp_path: Path) -> None:
    """A user's pass (`--shader`, linked for ir3 with the vertex stage lutao draws it with) and a
    package's VSMain/PSMain pair (with its own vertex stage): every phone costs them; a 9-tap blur
    makes nine fetches on each compiler, the sprite one."""
    (tmp_path / "blur.hlsl").write_text(BLUR)
    assert lutao("build", "--shader", str(tmp_path / "blur.hlsl"), "--out", str(tmp_path / "b1")).returncode == 0
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "sprite.hlsl").write_text(PAIR)
    assert lutao("init", str(pkg)).returncode == 0
    assert lutao("build", "--src", str(pkg), "--out", str(tmp_path / "b2")).returncode == 0
    for build, name, fetches in (("b1", "blur", 9), ("b2", "sprite_psmain", 1)):
        res = lutao("cost", "--root", str(tmp_path / build), "--out", str(tmp_path / f"c{build}"))
        assert res.returncode == 0, res.stderr
        rows = json.loads((tmp_path / f"c{build}" / "cost.json").read_text())["rows"]
        assert {(r["compiler"], r["target"]) for r in rows} == {("lima", "es100"), ("ir3", "es100"), ("ir3", "es300")}
        for r in rows:
            assert r["variant"] == name and "error" not in r, r
            assert r["texture_fetches"] == fetches, r
    sprite_ir3 = (tmp_path / "cb2" / "disasm" / "ir3-330" / "sprite_psmain.es300.txt").read_text()
    assert "sprite_vsmain.es300.vert" in sprite_ir3.splitlines()[0]       # linked with its own vertex stage
