"""TextureCube, Texture2DArray and Texture3D drawn by the conformance run on every runtime that binds
them (moderngl's GL, wgpu's Vulkan), each target's image against a NumPy golden of the lookup as the
GLSL ES 3.00 / Vulkan specifications define it (cube face selection, layer, slice); a planted port
bug in one target fails that target; the browser runtimes, whose bundle modules bind 2D textures
only, give an `unsupported` row that says so, never a pass; wrong inputs are refused by name.
Shaders and images are this test's own (engine style)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness.stages.artifacts import read_pixels, save_png

from .test_hardening import one_message, run

CUBE = """// An environment lookup as an engine writes it: a direction per pixel, sampled from a cube map.
TextureCube Env : register(t0);
SamplerState PointClamp : register(s0);
cbuffer Params : register(b0) { float Exposure; };

float4 main(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float theta = uv.x * 6.28318530718;
    float phi = (uv.y - 0.5) * 3.14159265359;
    float3 dir = float3(cos(phi) * cos(theta), sin(phi), cos(phi) * sin(theta));
    return float4(Env.Sample(PointClamp, dir).rgb * Exposure, 1.0);
}
"""
LAYERS = """Texture2DArray Layers : register(t0);
SamplerState PointClamp : register(s0);

float4 main(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float layer = floor(uv.x * 3.0);          // three bands, one layer each
    return Layers.Sample(PointClamp, float3(uv, layer));
}
"""
VOLUME = """Texture3D<float4> Grade : register(t0);
SamplerState PointClamp : register(s0);

float4 main(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return Grade.Sample(PointClamp, float3(uv, frac(uv.x * 2.0)));
}
"""
FACES = ("px", "nx", "py", "ny", "pz", "nz")
W, H = 96, 48
GPU_RUNTIMES = ["--runtime", "gl", "--runtime", "wgpu"]


def _images(t: Path, names: tuple[str, ...], n: int, seed: int) -> list[Path]:
    rng = np.random.default_rng(seed)
    out = []
    for name in names:
        p = t / f"{name}.png"
        save_png(p, rng.random((n, n, 3)))
        out.append(p)
    return out


def _texels(paths: list[Path]) -> np.ndarray:
    """The images as stored (row 0 = the file's top row), 0..1."""
    return np.stack([np.asarray(read_pixels(p)[0], dtype=np.float64)[..., :3] for p in paths])


def _uv() -> tuple[np.ndarray, np.ndarray]:
    """Pixel centres, row 0 = the bottom of the drawn image (uv.y = 0)."""
    return np.meshgrid((np.arange(W) + 0.5) / W, (np.arange(H) + 0.5) / H)


def _cube_golden(faces: np.ndarray) -> np.ndarray:
    """GLSL ES 3.00 section 3.8.10 / Vulkan's cube map face selection, nearest texel; a face's t = 0
    is its image's top row."""
    u, v = _uv()
    th, ph = u * 6.28318530718, (v - 0.5) * 3.14159265359
    rx, ry, rz = np.cos(ph) * np.cos(th), np.sin(ph), np.cos(ph) * np.sin(th)
    major = np.argmax(np.abs(np.stack([rx, ry, rz])), axis=0)
    face = np.choose(major, [np.where(rx > 0, 0, 1), np.where(ry > 0, 2, 3), np.where(rz > 0, 4, 5)])
    sc = np.choose(face, [-rz, rz, rx, rx, rx, -rx])
    tc = np.choose(face, [-ry, -ry, rz, -rz, -ry, -ry])
    ma = np.abs(np.choose(face, [rx, rx, ry, ry, rz, rz]))
    n = faces.shape[1]
    i = np.clip(np.floor(0.5 * (sc / ma + 1) * n).astype(int), 0, n - 1)
    j = np.clip(np.floor(0.5 * (tc / ma + 1) * n).astype(int), 0, n - 1)
    return faces[face, j, i]


def _layered_golden(layers: np.ndarray, which: np.ndarray) -> np.ndarray:
    """Layer or slice `which` per pixel, nearest texel at uv (a 2D image's v = 0 is its bottom row)."""
    u, v = _uv()
    n = layers.shape[1]
    i = np.clip(np.floor(u * n).astype(int), 0, n - 1)
    j = np.clip(np.floor(v * n).astype(int), 0, n - 1)
    return layers[which, n - 1 - j, i]


def _case(t: Path, kind: str) -> tuple[str, list[str], np.ndarray]:
    """(shader file, --input value, golden (H, W, 3) with row 0 = bottom)."""
    if kind == "cube":
        (t / "env.hlsl").write_text(CUBE)
        paths = _images(t, FACES, 4, 5)
        return "env.hlsl", ["--input", "Env=" + ",".join(map(str, paths)), "--uniform", "Exposure=1"], \
            _cube_golden(_texels(paths))
    u, _ = _uv()
    if kind == "array":
        (t / "layers.hlsl").write_text(LAYERS)
        paths = _images(t, ("l0", "l1", "l2"), 8, 6)
        return "layers.hlsl", ["--input", "Layers=" + ",".join(map(str, paths))], \
            _layered_golden(_texels(paths), np.floor(u * 3).astype(int))
    (t / "volume.hlsl").write_text(VOLUME)
    paths = _images(t, ("s0", "s1", "s2", "s3"), 8, 7)
    w = np.mod(u * 2.0, 1.0)
    return "volume.hlsl", ["--input", "Grade=" + ",".join(map(str, paths))], \
        _layered_golden(_texels(paths), np.clip(np.floor(w * 4).astype(int), 0, 3))


def _drawn(out: Path) -> dict[str, np.ndarray]:
    res = json.loads((out / "results.json").read_text())
    return {r["key"]: np.asarray(read_pixels(Path(r["images"]["exr"]))[0])[::-1, :, :3]
            for r in res["records"] if r.get("images")}


@pytest.mark.parametrize("kind", ["cube", "array", "volume"])
def test_each_texture_kind_draws_on_every_target_that_has_it_and_matches_the_numpy_golden(
        gl_ok: None, wgpu_ok: None, tmp_path: Path, capsys, kind: str) -> None:
    src, given, golden = _case(tmp_path, kind)
    code, _, err = run(capsys, "matrix", "--shader", tmp_path / src, *given, "--sampler", "PointClamp=nearest",
                       "--size", f"{W}x{H}", *GPU_RUNTIMES, "--out", tmp_path / "r",
                       *([] if kind == "cube" else ["--target", "es300", "--target", "es300-naga", "--target", "wgsl",
                                                     "--target", "wgsl-unroll"]))
    assert code == 0, err
    drawn = _drawn(tmp_path / "r")
    want = {"es300", "es300-naga", "wgsl", "wgsl-unroll"} | ({"es100"} if kind == "cube" else set())
    assert {k.rsplit(".", 1)[-1] for k in drawn} == want
    for key, img in drawn.items():
        # Nearest lookups: every pixel is one texel; a pixel on a face or texel boundary may round
        # either way (measured: none at this size).
        off = np.abs(img - golden).max(axis=2) > 1.0 / 512
        assert off.mean() <= 0.002, (key, off.mean())


def test_a_port_bug_in_one_targets_cube_lookup_fails_that_target(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                                 capsys) -> None:
    """D3D-to-GL ports flip a cube lookup's y: planted in es300 only, es300 fails and the others pass."""
    src, given, _ = _case(tmp_path, "cube")
    assert run(capsys, "build", "--shader", tmp_path / src, "--out", tmp_path / "b")[0] == 0
    frag = tmp_path / "b" / "glsl_es" / "env.es300.frag"
    text = frag.read_text()
    assert text.count("sin(_36)") == 1, text
    frag.write_text(text.replace("sin(_36)", "-sin(_36)"))
    code, _, err = run(capsys, "matrix", "--programs", tmp_path / "b", *given, "--sampler", "PointClamp=nearest",
                       "--size", f"{W}x{H}", *GPU_RUNTIMES, "--out", tmp_path / "r")
    assert code == 1, err
    res = {r["key"]: r["status"] for r in json.loads((tmp_path / "r" / "results.json").read_text())["records"]}
    assert res.pop("env.default.es300") == "fail"
    assert set(res.values()) == {"pass"}, res


def test_the_browser_runtimes_say_they_bind_2d_textures_only(tmp_path: Path, capsys) -> None:
    """Not drawn with a 2D image in a cube's place (which samples black on every target alike, a
    false pass): an `unsupported` row naming the texture and its kind."""
    src, given, _ = _case(tmp_path, "cube")
    assert run(capsys, "build", "--shader", tmp_path / src, "--out", tmp_path / "b")[0] == 0
    run(capsys, "matrix", "--programs", tmp_path / "b", *given, "--size", f"{W}x{H}",
        "--runtime", "webgl1", "--runtime", "webgpu", "--out", tmp_path / "r")
    recs = json.loads((tmp_path / "r" / "results.json").read_text())["records"]
    assert recs and all(r["status"] == "unsupported" and "Env (a TextureCube)" in r["reason"]
                        and "2D textures" in r["reason"] for r in recs), recs


@pytest.mark.parametrize("case, needles", [
    ("two", ("--input Env: 2 image(s)", "TextureCube", "six images")),
    ("sizes", ("--input Env:", "odd.png", "one size")),
    ("wide", ("a cube's faces are square", "w0.png")),
])
def test_a_cube_given_the_wrong_images_is_refused_by_name(tmp_path: Path, capsys, case: str, needles) -> None:
    (tmp_path / "env.hlsl").write_text(CUBE)
    paths = _images(tmp_path, FACES, 4, 5)
    if case == "two":
        chosen = paths[:2]
    elif case == "sizes":
        save_png(tmp_path / "odd.png", np.zeros((8, 8, 3)))
        chosen = [*paths[:5], tmp_path / "odd.png"]
    else:
        chosen = [tmp_path / f"w{i}.png" for i in range(6)]
        for p in chosen:
            save_png(p, np.zeros((4, 8, 3)))
    code, _, err = run(capsys, "matrix", "--shader", tmp_path / "env.hlsl", "--input",
                       "Env=" + ",".join(map(str, chosen)), "--uniform", "Exposure=1", *GPU_RUNTIMES,
                       "--out", tmp_path / "r")
    assert code == 2
    one_message(err, "matrix", *needles)
    assert not (tmp_path / "r" / "results.json").exists()      # (r/build is the --shader build, kept)


def test_a_2d_texture_given_several_images_is_refused(tmp_path: Path, capsys) -> None:
    from .test_hardening import GRADE
    (tmp_path / "g.hlsl").write_text(GRADE.replace("float4 main(float4 pos : SV_Position)",
                                                   "Texture2D Src; SamplerState S;\nfloat4 main(float4 pos : SV_Position)")
                                     .replace("return float4(0.25 * Gain, 0.5, 0.75, 1.0);",
                                              "return Src.Sample(S, pos.xy / 64.0) * Gain;"))
    a, b = _images(tmp_path, ("a", "b"), 4, 2)
    code, _, err = run(capsys, "matrix", "--shader", tmp_path / "g.hlsl", "--input", f"Src={a},{b}",
                       "--uniform", "Gain=1", *GPU_RUNTIMES, "--out", tmp_path / "r")
    assert code == 2
    one_message(err, "matrix", "--input Src: 2 image(s)", "Texture2D", "one image")


def test_a_file_name_with_a_comma_is_one_image(tmp_path: Path) -> None:
    from harness.conformance import inputs
    p = tmp_path / "a,b.png"
    save_png(p, np.zeros((2, 2, 3)))
    assert inputs.parse([f"T={p}"], [], [], None).images == {"T": (p,)}
    assert inputs.parse(["T=x.png, y.png"], [], [], None).images == {"T": (Path("x.png"), Path("y.png"))}


def test_the_golden_is_not_the_runners_own_mapping() -> None:
    """The cube golden is the specification's table: a face order swapped in it (+Y for -Y) makes it
    disagree with itself where those faces are seen, so the comparison above can fail."""
    faces = np.random.default_rng(0).random((6, 4, 4, 3))
    swapped = faces[[0, 1, 3, 2, 4, 5]]
    assert (np.abs(_cube_golden(faces) - _cube_golden(swapped)).max(axis=2) > 0.01).mean() > 0.2
