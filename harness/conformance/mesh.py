"""The mesh a vertex + fragment pair is drawn with (`lutao matrix --mesh`): lutao's quad or grid, or
a Wavefront OBJ of the user's, as per-vertex values by HLSL semantic. Pure data: the runners take
its attributes by each vertex stage's input locations (programs.py matches them by semantic)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import LutaoError

BUILT_IN = ("grid", "quad")
# OBJ statements that say nothing a vertex stage reads (objects, groups, smoothing, materials, lines).
IGNORED = ("o", "g", "s", "usemtl", "mtllib", "l", "p", "vp")
GRID_CELLS = 16


@dataclass(frozen=True)
class Mesh:
    name: str
    # Semantic (POSITION, TEXCOORD0, NORMAL, COLOR0, TANGENT0) -> (N, 4) float32, a triangle list.
    values: dict[str, np.ndarray]

    @property
    def count(self) -> int:
        return len(self.values["POSITION"])

    def attribute(self, semantic: str, width: int, where: str) -> np.ndarray:
        """The (N, width) values of one semantic (its first components: a vec2 POSITION is x, y)."""
        sem = canonical(semantic)
        if sem not in self.values:
            raise LutaoError(f"{where}: the vertex stage reads {semantic}, which the {self.name} mesh has not "
                             f"(it has {', '.join(sorted(self.values))}); give a --mesh with it")
        return np.ascontiguousarray(self.values[sem][:, :width], dtype=np.float32)

    def jittered(self, dx: float, dy: float) -> Mesh:
        """POSITION moved by (dx, dy) in its own units: with an identity-like transform the image
        moves by that much of clip space, which is what the conformance run's spread needs."""
        p = self.values["POSITION"].copy()
        p[:, 0] += dx
        p[:, 1] += dy
        return Mesh(self.name, self.values | {"POSITION": p})


def canonical(semantic: str) -> str:
    """HLSL's semantic spellings as one name: TEXCOORD is TEXCOORD0, COLOR COLOR0, NORMAL NORMAL0."""
    s = semantic.upper()
    if s in ("POSITION0", "SV_POSITION"):
        return "POSITION"
    return s + "0" if re.fullmatch(r"TEXCOORD|COLOR|NORMAL|TANGENT", s) else s


def _corners(x: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
    """Every semantic at positions (x, y) in [-1, 1], z = 0: uv from the bottom-left, a colour that
    varies across the mesh (so interpolation shows), a normal facing -z (toward a D3D camera)."""
    n = len(x)
    one, zero = np.ones(n), np.zeros(n)
    u, v = (x + 1) / 2, (y + 1) / 2
    return {"POSITION": np.stack([x, y, zero, one], 1), "TEXCOORD0": np.stack([u, v, zero, one], 1),
            "NORMAL0": np.stack([zero, zero, -one, zero], 1), "COLOR0": np.stack([u, v, 1 - u, one], 1),
            "TANGENT0": np.stack([one, zero, zero, one], 1)}


def grid(cells: int = GRID_CELLS) -> Mesh:
    """[-1, 1]^2 in cells x cells squares, two triangles each (per-vertex work interpolated across
    many triangles, where a quad's two would hide a wrong varying)."""
    g = np.linspace(-1.0, 1.0, cells + 1)
    x0, y0 = np.meshgrid(g[:-1], g[:-1])
    x1, y1 = x0 + 2.0 / cells, y0 + 2.0 / cells
    tri = [(x0, y0), (x1, y0), (x1, y1), (x0, y0), (x1, y1), (x0, y1)]
    xs = np.stack([t[0] for t in tri], -1).reshape(-1)
    ys = np.stack([t[1] for t in tri], -1).reshape(-1)
    return Mesh(f"built-in grid ({cells}x{cells})", {k: v.astype(np.float32) for k, v in _corners(xs, ys).items()})


def quad() -> Mesh:
    m = grid(1)
    return Mesh("built-in quad", m.values)


def load_obj(path: Path) -> Mesh:
    """A Wavefront OBJ's triangles (polygons fanned) with v, vt and vn: POSITION (x, y, z, 1),
    TEXCOORD0 and NORMAL0 where the file has them, COLOR0 from `v x y z r g b` where it has that."""
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except (OSError, UnicodeDecodeError) as e:
        raise LutaoError(f"--mesh {path}: cannot read it as an OBJ text file ({e}); give an .obj file, or "
                         f"{' or '.join(BUILT_IN)}") from None
    v, vt, vn, col, faces, lines = [], [], [], [], [], []
    for n, line in enumerate(text.splitlines(), 1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        if parts[0] in IGNORED:
            continue
        if parts[0] not in ("v", "vt", "vn", "f"):
            raise LutaoError(f"--mesh {path}:{n}: `{parts[0]}` is not an OBJ statement lutao reads (v, vt, vn, f; "
                             f"it skips {', '.join(IGNORED)}): {line.strip()[:60]}")
        try:
            if parts[0] == "v":
                v.append([float(x) for x in parts[1:4]])
                col.append([float(x) for x in parts[4:7]] if len(parts) >= 7 else None)
            elif parts[0] == "vt":
                vt.append([float(x) for x in parts[1:3]])
            elif parts[0] == "vn":
                vn.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f":
                corners = [tuple(int(i) if i else 0 for i in [*c.split("/"), "", ""][:3]) for c in parts[1:]]
                if len(corners) < 3:
                    raise ValueError("a face needs three corners")
                faces += [(corners[0], corners[k], corners[k + 1]) for k in range(1, len(corners) - 1)]
                lines += [n] * (len(corners) - 2)
        except ValueError as e:
            raise LutaoError(f"--mesh {path}:{n}: not an OBJ line lutao reads ({e}): {line.strip()[:60]}") from None
    if not faces:
        raise LutaoError(f"--mesh {path}: no faces (`f` lines); give a mesh with triangles")

    for f, n in zip(faces, lines, strict=True):
        for c in f:
            for i, table, what in ((c[0], v, "vertex"), (c[1], vt, "texture coordinate"), (c[2], vn, "normal")):
                if i and not 0 <= (i - 1 if i > 0 else len(table) + i) < len(table):
                    raise LutaoError(f"--mesh {path}:{n}: the face names {what} {i}, which the file does not have "
                                     f"(it has {len(table)})")

    def pick(table: list, i: int, what: str, n: int) -> list[float]:
        return table[i - 1 if i > 0 else len(table) + i][:n]
    corners = [c for f in faces for c in f]
    values = {"POSITION": np.array([[*pick(v, c[0], "vertex", 3), 1.0] for c in corners])}
    if all(c[1] for c in corners):
        values["TEXCOORD0"] = np.array([[*pick(vt, c[1], "texture coordinate", 2), 0.0, 1.0] for c in corners])
    if all(c[2] for c in corners):
        values["NORMAL0"] = np.array([[*pick(vn, c[2], "normal", 3), 0.0] for c in corners])
    if all(x is not None for x in col):
        values["COLOR0"] = np.array([[*col[c[0] - 1 if c[0] > 0 else len(col) + c[0]], 1.0] for c in corners])
    if not np.isfinite(values["POSITION"]).all():
        raise LutaoError(f"--mesh {path}: holds NaN or infinite positions")
    return Mesh(str(path), {k: a.astype(np.float32) for k, a in values.items()})


def get(spec: str | None) -> Mesh:
    """--mesh: `grid` (the default), `quad`, or an .obj file."""
    if spec in (None, "grid"):
        return grid()
    if spec == "quad":
        return quad()
    p = Path(spec)
    if not p.is_file():
        raise LutaoError(f"--mesh {spec}: no such file; give {' or '.join(BUILT_IN)} or a Wavefront .obj file")
    return load_obj(p)
