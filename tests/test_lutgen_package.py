"""lutgen as a distribution of its own: installed alone (NumPy only), its file format read back
from a file another tool made, its own command."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

import lutgen

from .checkout import REPO_ROOT
from .conftest import lutao

SCRIPT = """
import sys
import numpy as np
import lutgen
assert "OpenImageIO" not in sys.modules, "import lutgen pulled in OpenImageIO"
lut = lutgen.bake_lut(lutgen.noise_texture(16, 0), lutgen.PAPER_KERNEL, "paper")
assert lut.shape == (16, 256, 4) and lut.dtype == np.float32
assert np.allclose(lutgen.decode_lut(lutgen.quantize(lut, "rgba16f"), "paper"),
                   lutgen.reflect_rays(lutgen.noise_texture(16, 0), lutgen.PAPER_KERNEL, "paper"), atol=2e-3)
try:
    lutgen.write("lut.png", lut, "rgba8")
except lutgen.MissingExtra as e:
    print("MISSING:", e)
from importlib.metadata import version
print("VERSION:", version("lutgen"), lutgen.__version__)
"""


@pytest.fixture(scope="module")
def lone_venv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh virtual environment holding NumPy and, installed with --no-deps, lutgen -- nothing else."""
    root = tmp_path_factory.mktemp("lone")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    res = subprocess.run([py, "-m", "pip", "install", "-q", f"numpy=={np.__version__}"], capture_output=True,
                         text=True, timeout=600)
    if res.returncode != 0:
        pytest.skip(f"cannot install NumPy into a fresh venv (is PyPI reachable?): {res.stderr.strip()[-300:]}")
    # A copy, so pip's in-tree build leaves nothing in the repository.
    src = root / "lutgen"
    shutil.copytree(REPO_ROOT / "lutgen", src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    subprocess.run([py, "-m", "pip", "install", "-q", "--no-deps", str(src)], check=True, capture_output=True,
                   timeout=600)
    return venv


def test_lutgen_installs_and_bakes_with_numpy_alone(lone_venv: Path, tmp_path: Path) -> None:
    py = lone_venv / "bin" / "python"
    listed = subprocess.run([py, "-m", "pip", "list", "--format=freeze"], capture_output=True, text=True).stdout
    assert {ln.split("==")[0].lower() for ln in listed.split()} <= {"numpy", "lutgen", "pip", "setuptools", "wheel"}
    res = subprocess.run([py, "-c", SCRIPT], capture_output=True, text=True, cwd=tmp_path,
                         env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert res.returncode == 0, res.stderr
    assert "MISSING:" in res.stdout and "pip install 'lutgen[io]'" in res.stdout
    assert f"VERSION: {lutgen.__version__} {lutgen.__version__}" in res.stdout
    assert not (tmp_path / "lut.png").exists()


def test_lutgen_command_without_openimageio_says_which_extra(lone_venv: Path, tmp_path: Path) -> None:
    res = subprocess.run([lone_venv / "bin" / "lutgen", "bake", "-o", "x.png"], capture_output=True, text=True,
                         cwd=tmp_path)
    assert res.returncode == 2 and "lutgen[io]" in res.stderr and "Traceback" not in res.stderr


def _figure4_unity_png(path: Path, noise: np.ndarray) -> None:
    """The paper's C# bake (figure 4) loop for loop, in float32 as C# computes, stored the way Unity
    stores it: SetPixel into an RGBA32 texture (Color32 = round(clamp01(c) * 255)), EncodeToPNG
    (the texture's top row first). No lutgen code is used."""
    k = [(0.5381, 0.1856, -0.4319), (0.1379, 0.2486, 0.4430), (0.3371, 0.5679, -0.0057),
         (-0.6999, -0.0451, -0.0019), (0.0689, -0.1598, -0.8547), (0.0560, 0.0069, -0.1843),
         (-0.0146, 0.1402, 0.0762), (0.0100, -0.1924, -0.0344), (-0.3577, -0.5301, -0.4358),
         (-0.3169, 0.1063, 0.0158), (0.0103, -0.5869, 0.0046), (-0.0897, -0.4940, 0.3287),
         (0.7119, -0.0154, -0.0918), (-0.0533, 0.0596, -0.5411), (0.0352, -0.0631, 0.5460),
         (-0.4776, 0.2847, -0.0271)]
    f = np.float32
    tex = np.zeros((16, 256, 4), np.uint8)          # [y][x], y = 0 at the bottom as GetPixel/SetPixel
    for i_sam in range(16):
        s = [f(c) for c in k[i_sam]]
        for x in range(16):
            for y in range(16):
                r = [f(c) for c in noise[y, x]]
                dot = f(s[0] * r[0] + s[1] * r[1] + s[2] * r[2])
                ray = [f(s[c] - f(f(2.0) * r[c]) * dot) for c in range(3)]
                sign = f(4 * (ray[0] < 0) + 2 * (ray[1] < 0) + 1 * (ray[2] < 0))
                col = [abs(ray[0]), abs(ray[1]), abs(ray[2]), f(sign / f(256.0))]
                add_x, add_y = (i_sam % 16) * 16, (i_sam // 16) * 16
                tex[add_y + y, add_x + x] = [round(min(max(float(c), 0.0), 1.0) * 255) for c in col]
    # EncodeToPNG writes the bytes as they are; OpenImageIO would un-premultiply them unless told
    # the alpha is unassociated.
    spec = oiio.ImageSpec(256, 16, 4, "uint8")
    spec.attribute("oiio:UnassociatedAlpha", 1)
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec) and out.write_image(np.ascontiguousarray(tex[::-1])) and out.close()


def test_a_lut_baked_by_the_papers_unity_code_reads_back_to_the_same_rays(tmp_path: Path) -> None:
    noise = lutgen.noise_texture(16, 5)
    p = tmp_path / "unity_lut.png"
    _figure4_unity_png(p, noise)
    with pytest.raises(lutgen.LutgenError, match=r"unity_lut\.png.*encoding="):
        lutgen.read(p)
    img = lutgen.read(p, encoding="paper")
    assert img.fmt == "rgba8" and img.meta["samples"] == 16 and img.meta["noise_size"] == 16
    rays = lutgen.reflect_rays(noise, lutgen.PAPER_KERNEL, "paper")
    got = lutgen.decode_lut(img.lut, "paper")
    # Every sign is the bake's, and every component is |ray| clipped to [0, 1], to within 8 bits.
    assert np.array_equal(got < 0, (rays < 0) & (got != 0))
    np.testing.assert_allclose(np.abs(got), np.clip(np.abs(rays), 0, 1), atol=0.5 / 255 + 1e-6)
    # And it is the very texture lutgen bakes and stores as rgba8.
    assert np.array_equal(img.lut, lutgen.quantize(lutgen.bake_lut(noise, lutgen.PAPER_KERNEL, "paper"), "rgba8"))


def test_written_files_carry_the_version_and_format(tmp_path: Path) -> None:
    lut = lutgen.bake_lut(lutgen.noise_texture(8, 0), lutgen.kernel(4, 0), "normalized")
    img = lutgen.read(lutgen.write(tmp_path / "l.png", lut, "rgba8", {"encoding": "normalized"}))
    assert img.meta["lutgen_version"] == lutgen.__version__ and img.meta["file_format"] == 1
    assert (img.meta["samples"], img.meta["noise_size"]) == (4, 8)
    with pytest.raises(lutgen.LutgenError, match="metadata says samples = 16"):
        lutgen.write(tmp_path / "m.png", lut, "rgba8", {"encoding": "normalized", "samples": 16})


def test_both_commands_take_the_same_options_and_write_the_same_lut(tmp_path: Path) -> None:
    opts = ["--encoding", "corrected", "--format", "rgba16f", "--seed", "3", "--samples", "8", "--noise-size", "8"]
    res = lutao("bake", "-o", str(tmp_path / "a.exr"), *opts)
    assert res.returncode == 0, res.stderr
    res = subprocess.run([sys.executable, "-m", "lutgen", "bake", "-o", str(tmp_path / "b.exr"), *opts],
                         capture_output=True, text=True, cwd=REPO_ROOT)
    assert res.returncode == 0, res.stderr
    a, b = lutgen.read(tmp_path / "a.exr"), lutgen.read(tmp_path / "b.exr")
    assert np.array_equal(a.lut, b.lut) and a.meta == b.meta


def test_a_lut_too_wide_for_any_gpu_is_refused_before_any_work(tmp_path: Path) -> None:
    res = subprocess.run([sys.executable, "-m", "lutgen", "bake", "-o", str(tmp_path / "x.png"), "--samples",
                          "100000"], capture_output=True, text=True, cwd=REPO_ROOT, timeout=20)
    assert res.returncode == 2 and "16384" in res.stderr and "Traceback" not in res.stderr
    assert not list(tmp_path.iterdir())
