"""How closely the targets of `lutao matrix --shader` agree on this machine: the measurement that
sets harness/conformance/thresholds.toml. Draws the test shaders (tests/shaders/) and lutao's own
SSAO programs (built as a user's HLSL, at the scenes' own inputs, 160x90) on every target, at highp
and under the mediump policy, and prints per program the largest judged difference beyond the
renderers' spread, the share of pixels over `fail`, and the share that jumps (ambiguous).

    .venv/bin/python bench/conformance_agreement.py [--out out/conformance_agreement]

Writes agreement.json in --out."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.files import atomic_write  # noqa: E402

W, H = 64, 48


def _lutao(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "harness.cli", *args], cwd=ROOT, check=True, capture_output=True)


def _inputs(tmp: Path) -> dict[str, Path]:
    import OpenImageIO as oiio
    rng = np.random.default_rng(22)
    y, x = np.mgrid[0:H, 0:W]
    hdr = np.stack([x / W * 2.0, y / H * 1.5, 0.5 + 0.5 * np.sin(x * 0.3) * np.cos(y * 0.2), np.ones((H, W))], -1)
    hdr[..., :3] += rng.uniform(0, 0.5, (H, W, 3))
    ldr = (rng.uniform(0, 1, (H, W, 4)) * 255).round().astype(np.uint8)
    ldr[..., 3] = 255
    paths = {"hdr": tmp / "hdr.exr", "ldr": tmp / "ldr.png"}
    oiio.ImageBuf(hdr.astype(np.float32)).write(str(paths["hdr"]), "half")
    oiio.ImageBuf(ldr).write(str(paths["ldr"]))
    for scene in ("crease", "contact"):
        _lutao("scenes", "export", "--out", str(tmp), "--scene", scene, "--resolution", "160x90")
        paths[scene] = tmp / f"{scene}_160x90.depthnormals.png"
    _lutao("bake", "-o", str(tmp / "lut.png"))
    paths["lut"] = tmp / "lut.png"
    noise = rng.integers(0, 256, (16, 16, 4)).astype(np.uint8)
    noise[..., 3] = 255
    oiio.ImageBuf(noise).write(str(tmp / "noise.png"))
    paths["noise"] = tmp / "noise.png"
    return paths


def _cases(p: dict[str, Path], tmp: Path) -> dict[str, list[str]]:
    sh = ROOT / "tests" / "shaders"
    tonemap = ["--shader", str(sh / "tonemap.hlsl"), "--entry", "PSMain", "--input", f"SceneColor={p['hdr']}",
               "--uniform", "Exposure=0.5", "--uniform", "WhitePoint=4", "--uniform", "TapCount=3",
               "--uniform", f"TexelSize={1 / W},{1 / H}"]
    out = {"tonemap": tonemap,
           "bloom.hq": ["--shader", str(sh / "bloom.hlsl"), "--entry", "FragUpsample", "--define", "HIGH_QUALITY=true",
                        "--input", f"SceneColor={p['ldr']}", "--input", f"BloomLow={p['hdr']}",
                        "--uniform", "TexelSize=0.013,0.017,64,48", "--uniform", "Intensity=0.7"],
           "lod_fetch": ["--shader", str(sh / "lod_fetch.hlsl"), "--entry", "Main", "--input", f"Source={p['ldr']}",
                         "--uniform", "Offset=0.013,0.021", "--uniform", "Lod=0", "--sampler", "PointClamp=nearest"]}
    for scene in ("crease", "contact"):
        params = json.loads((tmp / f"{scene}_160x90.json").read_text())["shader_params"]
        common = ["--input", f"_CameraDepthNormalsTexture={p[scene]}", "--sampler", "_CameraDepthNormalsTexture=nearest"]
        for k in ("_SampleRange", "_Area", "_Falloff", "_NoiseFactor", "_ProjectionParams"):
            common += ["--uniform", f"{k}={','.join(str(float(v)) for v in np.atleast_1d(params[k]))}"]
        noise = ["--input", f"_NoiseTex={p['noise']}", "--sampler", "_NoiseTex=nearest,repeat"]
        cam = ["--uniform", f"_CameraParams={','.join(str(float(v)) for v in params['_CameraParams'])}"]
        out[f"ssao_reflect/{scene}"] = ["--shader", str(ROOT / "hlsl_src/ssao_reflect.hlsl"), *common, *noise]
        out[f"ssao_lut/{scene}"] = ["--shader", str(ROOT / "hlsl_src/ssao_lut.hlsl"), *common,
                                    "--input", f"_SampleTex={p['lut']}", "--sampler", "_SampleTex=nearest,repeat"]
        out[f"hbao/{scene}"] = ["--shader", str(ROOT / "hlsl_src/hbao.hlsl"), *common, *noise, *cam]
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "out" / "conformance_agreement"))
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="lutao-agreement-") as t:
        tmp = Path(t)
        p = _inputs(tmp)
        for name, args in _cases(p, tmp).items():
            for precision in ("highp", "mediump"):
                run = tmp / f"{name.replace('/', '_')}.{precision}"
                subprocess.run([sys.executable, "-m", "harness.cli", "matrix", *args, "--precision", precision,
                                "--out", str(run)], cwd=ROOT, capture_output=True)
                recs = json.loads((run / "results.json").read_text())["records"]
                for r in recs:
                    for check, c in r.get("checks", {}).items():
                        rows.append({"program": name, "policy": precision, "target": r["target"],
                                     "precision": r["precision"], "check": check, "status": r["status"],
                                     "max": c.get("max"), "fail_percent": c.get("fail_percent"),
                                     "ambiguous_percent": r.get("ambiguous_percent")})
    out = Path(a.out)
    atomic_write(out / "agreement.json", json.dumps(rows, indent=1) + "\n")
    print(f"{'program':22} {'policy':8} {'check':12} {'targets':>7} {'max beyond spread':>18} {'% over fail':>11} {'ambiguous %':>11}")
    keys = sorted({(r["program"], r["policy"], r["check"]) for r in rows})
    for prog, pol, check in keys:
        mine = [r for r in rows if (r["program"], r["policy"], r["check"]) == (prog, pol, check)]
        print(f"{prog:22} {pol:8} {check:12} {len(mine):>7} {max(r['max'] for r in mine):>18.3g} "
              f"{max(r['fail_percent'] for r in mine):>11.3g} {mine[0]['ambiguous_percent']:>11.3g}")
    print(f"rows: {out / 'agreement.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
