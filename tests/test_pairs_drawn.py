"""A vertex + fragment pair is drawn with a mesh and judged (issue 30 item 5): an engine-style
VSMain/PSMain sprite with loose globals and a non-symmetric matrix, built as a package, drawn on GL
and wgpu with lutao's grid, quad or the user's OBJ, each target's image against a NumPy golden of
the transform and the lookup; a port bug in one target's vertex stage (the matrix transposed, a
varying swapped) fails that target only; what the vertex stage reads is demanded."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness.stages.artifacts import read_pixels, save_png

from .test_hardening import one_message, run

SPRITE = """// A sprite pass as engines write it: one file, VSMain + PSMain, loose globals and a matrix.
float4x4 _MVP;
float4 _Tint;
Texture2D _MainTex;
SamplerState sampler_MainTex;

struct VSIn { float3 pos : POSITION; float2 uv : TEXCOORD0; };
struct VSOut { float4 pos : SV_Position; float2 uv : TEXCOORD0; };

VSOut VSMain(VSIn v)
{
    VSOut o;
    o.pos = mul(_MVP, float4(v.pos, 1.0));
    o.uv = v.uv;
    return o;
}

float4 PSMain(VSOut i) : SV_Target
{
    return _MainTex.Sample(sampler_MainTex, i.uv) * _Tint;
}
"""
# Rows as HLSL writes them: a rotation, a non-uniform scale and a shift (not symmetric, so a
# transposed upload moves the sprite).
MVP = np.array([[0.8, 0.1, 0.0, 0.05], [-0.1, 0.7, 0.0, 0.02], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
TINT = (1.0, 0.9, 0.8, 1.0)
N = 64
GPU = ["--runtime", "gl", "--runtime", "wgpu"]


def _package(t: Path) -> Path:
    pkg = t / "pkg"
    pkg.mkdir()
    (pkg / "sprite.hlsl").write_text(SPRITE)
    assert run_ok("init", pkg)
    return pkg


def run_ok(*args: object) -> bool:
    from harness import cli
    try:
        return cli.main([str(a) for a in args]) == 0
    except SystemExit as e:
        return e.code == 0


def _texture(t: Path) -> Path:
    p = t / "tex.png"
    save_png(p, np.random.default_rng(1).random((16, 16, 3)))
    return p


def _args(t: Path, build: Path, mvp: np.ndarray = MVP, *extra: str) -> list[object]:
    return ["matrix", "--programs", build, "--input", f"_MainTex={_texture(t)}",
            "--uniform", "_MVP=" + ",".join(f"{x:g}" for x in mvp.reshape(-1)),
            "--uniform", "_Tint=" + ",".join(map(str, TINT)), "--sampler", "sampler_MainTex=nearest",
            "--size", f"{N}x{N}", *GPU, "--out", t / "r", *extra]


def _golden(tex: Path, mvp: np.ndarray = MVP) -> np.ndarray:
    """The sprite's [-1, 1]^2 through the matrix, the texture NEAREST at its uv, black around it;
    row 0 = the bottom of the drawn image (clip y = -1)."""
    img = np.asarray(read_pixels(tex)[0], dtype=np.float64)[..., :3]      # the file's top row first
    c = (np.arange(N) + 0.5) / N * 2 - 1
    cx, cy = np.meshgrid(c, c)
    a, shift = mvp[:2, :2], mvp[:2, 3]
    xy = np.einsum("ij,hwj->hwi", np.linalg.inv(a), np.stack([cx - shift[0], cy - shift[1]], -1))
    inside = (np.abs(xy) <= 1).all(-1)
    n = img.shape[0]
    i = np.clip(np.floor((xy[..., 0] + 1) / 2 * n).astype(int), 0, n - 1)
    j = np.clip(np.floor((xy[..., 1] + 1) / 2 * n).astype(int), 0, n - 1)
    return np.where(inside[..., None], img[n - 1 - j, i] * np.array(TINT[:3]), 0.0)


def _records(out: Path) -> dict[str, dict]:
    return {r["key"]: r for r in json.loads((out / "results.json").read_text())["records"]}


def _image(rec: dict) -> np.ndarray:
    return np.asarray(read_pixels(Path(rec["images"]["exr"]))[0])[::-1, :, :3]


@pytest.mark.parametrize("mesh", ["grid", "quad"])
def test_a_pair_draws_on_every_target_and_matches_the_numpy_golden(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                                   capsys, mesh: str) -> None:
    pkg = _package(tmp_path)
    assert run_ok("build", "--src", pkg, "--out", tmp_path / "b")
    code, _, err = run(capsys, *_args(tmp_path, tmp_path / "b", MVP, "--mesh", mesh))
    assert code == 0, err
    recs = _records(tmp_path / "r")
    assert {k.rsplit(".", 1)[-1] for k in recs} == {"es100", "es300", "es300-naga", "wgsl", "wgsl-unroll"}
    golden = _golden(tmp_path / "tex.png")
    for key, rec in recs.items():
        assert rec["status"] == "pass", (key, rec)
        # NEAREST lookups at a texel edge, or the sprite's edge through a pixel centre, may round
        # either way (measured: no pixel off at 64x64).
        off = np.abs(_image(rec) - golden).max(axis=2) > 2 / 255
        assert off.mean() <= 0.002, (key, off.sum())


@pytest.mark.parametrize("plant", ["matrix_transposed_es300", "uv_swapped_wgsl"])
def test_a_port_bug_in_one_targets_vertex_stage_fails_that_target(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                                   capsys, plant: str) -> None:
    pkg = _package(tmp_path)
    build = tmp_path / "b"
    assert run_ok("build", "--src", pkg, "--out", build)
    if plant == "matrix_transposed_es300":     # a row/column-major mix-up, the commonest port bug
        f = build / "glsl_es" / "sprite_vsmain.es300.vert"
        old, new, edited = "vec4(a_POSITION, 1.0) * spvWorkaroundRowMajor(_Globals_vs._MVP)", \
            "spvWorkaroundRowMajor(_Globals_vs._MVP) * vec4(a_POSITION, 1.0)", "sprite_psmain.default.es300"
    else:
        f = build / "wgsl" / "sprite_vsmain.wgsl"
        old, new, edited = "v_TEXCOORD0_ = _e8;", "v_TEXCOORD0_ = _e8.yx;", "sprite_psmain.default.wgsl"
    text = f.read_text()
    assert text.count(old) == 1, text
    f.write_text(text.replace(old, new))
    code, _, err = run(capsys, *_args(tmp_path, build))
    assert code == 1, err
    status = {k: r["status"] for k, r in _records(tmp_path / "r").items()}
    assert status.pop(edited) == "fail"
    assert set(status.values()) == {"pass"}, status


def test_what_the_vertex_stage_reads_is_demanded(tmp_path: Path, capsys) -> None:
    pkg = _package(tmp_path)
    assert run_ok("build", "--src", pkg, "--out", tmp_path / "b")
    args = [a for a in _args(tmp_path, tmp_path / "b")]
    i = args.index("--uniform")
    del args[i:i + 2]                                              # no _MVP
    code, _, err = run(capsys, *args)
    assert code == 2
    one_message(err, "matrix", "the programs read the uniforms _MVP", "--uniform _MVP=V")


def test_a_users_obj_mesh_is_drawn_and_a_bad_one_is_named(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                          capsys) -> None:
    """One triangle of the user's (the sprite's lower-left half), positions and uvs from the file."""
    pkg = _package(tmp_path)
    assert run_ok("build", "--src", pkg, "--out", tmp_path / "b")
    obj = tmp_path / "tri.obj"
    obj.write_text("# lower-left half of the sprite\nv -1 -1 0\nv 1 -1 0\nv -1 1 0\n"
                   "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    ident = np.eye(4)
    code, _, err = run(capsys, *_args(tmp_path, tmp_path / "b", ident, "--mesh", obj))
    assert code == 0, err
    c = (np.arange(N) + 0.5) / N * 2 - 1
    cx, cy = np.meshgrid(c, c)
    lower = (cx + cy) < -2 / N           # clear of the diagonal, which pixels may take either way
    upper = (cx + cy) > 2 / N
    golden = _golden(tmp_path / "tex.png", ident)
    for key, rec in _records(tmp_path / "r").items():
        img = _image(rec)
        assert np.abs(img - golden)[lower].max() <= 2 / 255, key
        assert np.abs(img[upper]).max() == 0.0, key                 # the other half is not drawn
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nf 1 2 x\n")
    code, _, err = run(capsys, *_args(tmp_path, tmp_path / "b", ident, "--mesh", bad, "--force"))
    assert code == 2
    one_message(err, "matrix", f"--mesh {bad}:3", "not an OBJ line")


def test_a_mesh_for_a_build_without_pairs_is_refused(tmp_path: Path, capsys) -> None:
    from .test_hardening import GRADE
    (tmp_path / "g.hlsl").write_text(GRADE)
    code, _, err = run(capsys, "matrix", "--shader", tmp_path / "g.hlsl", "--uniform", "Gain=1", "--size", "8x8",
                       "--mesh", "quad", *GPU, "--out", tmp_path / "r")
    assert code == 2
    one_message(err, "matrix", "--mesh quad", "no program", "vertex stage of its own")


def test_the_browser_runtimes_say_a_pair_is_drawn_elsewhere(tmp_path: Path, capsys) -> None:
    pkg = _package(tmp_path)
    assert run_ok("build", "--src", pkg, "--out", tmp_path / "b")
    args = [a for a in _args(tmp_path, tmp_path / "b") if a not in GPU] + ["--runtime", "webgl2"]
    run(capsys, *args)
    recs = _records(tmp_path / "r")
    assert recs and all(r["status"] == "unsupported" and "vertex + fragment pair" in r["reason"]
                        for r in recs.values()), recs


VS_FILE = """float4x4 _MVP;
struct VSIn { float3 pos : POSITION; float2 uv : TEXCOORD0; };
struct VSOut { float4 pos : SV_Position; float2 uv : TEXCOORD0; };
VSOut VSMain(VSIn v) { VSOut o; o.pos = mul(_MVP, float4(v.pos, 1.0)); o.uv = v.uv; return o; }
"""
PS_FILE = """float4 _Tint;
Texture2D _MainTex;
SamplerState sampler_MainTex;
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return _MainTex.Sample(sampler_MainTex, uv) * _Tint;
}
"""


def _two_files(t: Path, vertex: str = "sprite_vs") -> Path:
    pkg = t / "pkg2"
    pkg.mkdir()
    (pkg / "sprite_vs.hlsl").write_text(VS_FILE)
    (pkg / "sprite_ps.hlsl").write_text(PS_FILE)
    assert run_ok("init", pkg)
    toml = pkg / "lutao.toml"
    toml.write_text(toml.read_text().replace('entry = "PSMain"\nstage = "frag"\n',
                                             f'entry = "PSMain"\nstage = "frag"\nvertex = "{vertex}"\n'))
    return pkg


def test_a_pair_of_two_files_links_and_draws_each_with_its_own_globals(gl_ok: None, wgpu_ok: None,
                                                                       tmp_path: Path, capsys) -> None:
    """Each file's loose globals are its own $Global: without separate blocks GL refuses to link
    one `_Globals` of two types and WebGPU makes no pipeline of one binding with two layouts."""
    pkg = _two_files(tmp_path)
    code, _, err = run(capsys, "build", "--src", pkg, "--out", tmp_path / "b")
    assert code == 0, err
    assert "_Globals_vs" in (tmp_path / "b" / "glsl_es" / "sprite_vs.es300.vert").read_text()
    code, _, err = run(capsys, *_args(tmp_path, tmp_path / "b"))
    assert code == 0, err
    golden = _golden(tmp_path / "tex.png")
    recs = _records(tmp_path / "r")
    assert len(recs) == 5
    for key, rec in recs.items():
        off = np.abs(_image(rec) - golden).max(axis=2) > 2 / 255
        assert rec["status"] == "pass" and off.mean() <= 0.002, (key, off.sum())


def test_a_vertex_key_that_names_no_vertex_shader_is_refused(tmp_path: Path, capsys) -> None:
    pkg = _two_files(tmp_path, vertex="sprite_ps")
    code, _, err = run(capsys, "build", "--src", pkg, "--out", tmp_path / "b")
    assert code == 2
    one_message(err, "build", "vertex = 'sprite_ps'", 'stage = "vert"', "sprite_vs")


def test_stages_that_do_not_fit_are_a_row_with_wgpus_reason_not_a_traceback(gl_ok: None, wgpu_ok: None,
                                                                             tmp_path: Path, capsys) -> None:
    """The fragment file reads TEXCOORD1, the vertex file writes TEXCOORD0 (a new user's trial):
    the build names each target's link failure with the drivers' reasons; the run gives each
    program a render_error row, wgpu's cause included (it was a traceback)."""
    pkg = _two_files(tmp_path)
    (pkg / "sprite_ps.hlsl").write_text(PS_FILE.replace("uv : TEXCOORD0", "uv : TEXCOORD1"))
    code, _, err = run(capsys, "build", "--src", pkg, "--out", tmp_path / "b")
    assert code == 4
    assert "disagree with the drivers" in err and "v_TEXCOORD1' has no matching output" in err
    assert "is not provided by the previous stage outputs" in err        # wgpu's reason, not "Validation Error"
    code, _, err = run(capsys, *_args(tmp_path, tmp_path / "b"))
    assert code == 1, err
    recs = _records(tmp_path / "r")
    assert recs and all(r["status"] == "render_error" for r in recs.values()), recs
    assert "wgpu makes no pipeline of its stages" in recs["sprite_ps.default.wgsl"]["reason"]


@pytest.mark.parametrize("text, needles", [
    ("v 0 0 0\nv 1 0 0\nfoo bar\n", ("bad.obj:3", "`foo` is not an OBJ statement")),
    ("o thing\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", ("bad.obj:5", "vertex 4", "it has 3")),
])
def test_an_obj_line_lutao_cannot_read_is_named_by_line(tmp_path: Path, capsys, text: str, needles) -> None:
    from harness.conformance import mesh
    from harness.errors import LutaoError
    bad = tmp_path / "bad.obj"
    bad.write_text(text)
    with pytest.raises(LutaoError) as e:
        mesh.get(str(bad))
    for n in needles:
        assert n in str(e.value), str(e.value)


def test_a_failing_golden_images_heat_map_is_against_the_golden(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                                capsys) -> None:
    """The map of a program that fails --expect shows where it differs from the golden image (it
    showed the differential, flat where the targets agree)."""
    pkg = _package(tmp_path)
    assert run_ok("build", "--src", pkg, "--out", tmp_path / "b")
    golden = _golden(_texture(tmp_path))
    golden[: N // 2] = 0.0                                      # the golden image's bottom half wrong
    gpath = tmp_path / "golden.png"
    save_png(gpath, golden)                                     # (save_png takes row 0 = bottom)
    code, _, err = run(capsys, *_args(tmp_path, tmp_path / "b"), "--expect", gpath)
    assert code == 1, err
    rec = _records(tmp_path / "r")["sprite_psmain.default.es300"]
    assert rec["status"] == "fail" and rec["checks"]["expect"]["verdict"] == "fail"
    heat = np.asarray(read_pixels(Path(rec["images"]["diff"]))[0])[::-1]
    zero = heat[-1, -1]                                         # a corner: black in both, no difference
    differs = np.abs(heat - zero).max(axis=2) > 0.1
    # The golden's top half agrees (up to its 8-bit rounding); its zeroed bottom half shows.
    assert differs[N // 2:].mean() < 0.02 and differs[: N // 2].mean() > 0.2, \
        (differs[N // 2:].mean(), differs[: N // 2].mean())
