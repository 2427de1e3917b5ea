"""What a user's program is drawn with: `--input NAME=IMAGE` (read by OpenImageIO), `--uniform
K=V[,V...]`, `--sampler NAME=FILTER[,WRAP]`, `--size WxH`; each checked against what the programs
read, so a typo is refused by name instead of drawing zeros."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import LutaoError
from ..runners.common import INT_TYPES, Attribute, DrawInputs, TextureInput
from ..toolchain.reflection import components as reflection_components
from .mesh import Mesh
from .programs import Drawable

FILTERS, WRAPS = ("linear", "nearest"), ("clamp", "repeat")
DEFAULT_SAMPLER = ("linear", "clamp")


@dataclass
class Given:
    # Texture name -> its image files: one for a Texture2D; a TextureCube's six faces (+X, -X, +Y,
    # -Y, +Z, -Z), a Texture2DArray's layers or a Texture3D's slices, in order.
    images: dict[str, tuple[Path, ...]]
    uniforms: dict[str, tuple[float, ...]]
    samplers: dict[str, tuple[str, str]]
    size: tuple[int, int] | None
    mesh: str | None = None      # --mesh: grid (default), quad or an .obj, for vertex + fragment pairs


def _split(spec: str, flag: str, example: str) -> tuple[str, str]:
    name, sep, value = spec.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise LutaoError(f"{flag} {spec!r}: write {flag} {example}")
    return name.strip(), value.strip()


def _once(flag: str, name: str, seen: dict) -> str:
    """A name given twice would silently take the last value: refuse it instead."""
    if name in seen:
        raise LutaoError(f"{flag} {name} is given twice; give each name once")
    return name


def parse(inputs: list[str], uniforms: list[str], samplers: list[str], size: str | None,
          mesh: str | None = None) -> Given:
    images = {}
    for s in inputs:
        n, v = _split(s, "--input", "NAME=IMAGE (the HLSL texture's name; NAME=A,B,... for a cube's six faces, an "
                      "array's layers or a volume's slices)")
        # A file whose own name holds a comma is one image; otherwise a comma separates images.
        parts = [v] if Path(v).is_file() or "," not in v else [x.strip() for x in v.split(",")]
        if not all(parts):
            raise LutaoError(f"--input {s!r}: an empty image name in the list; write NAME=A.png,B.png,...")
        images[_once("--input", n, images)] = tuple(Path(x) for x in parts)
    values = {}
    for s in uniforms:
        n, v = _split(s, "--uniform", "NAME=V[,V...] (a member of the shader's constants)")
        try:
            vec = tuple(float(x) for x in v.split(","))
        except ValueError:
            raise LutaoError(f"--uniform {s!r}: {v!r} is not a number or a comma-separated vector") from None
        if not all(np.isfinite(vec)):
            # A NaN or infinite constant makes every image NaN, which no check can judge.
            raise LutaoError(f"--uniform {s!r}: NaN and infinity are not values a shader can be judged at; give "
                             "finite numbers")
        values[_once("--uniform", n, values)] = vec
    states = {}
    for s in samplers:
        n, v = _split(s, "--sampler", "NAME=linear|nearest[,clamp|repeat]")
        _once("--sampler", n, states)
        f, _, w = v.partition(",")
        w = w or "clamp"
        if f not in FILTERS or w not in WRAPS:
            raise LutaoError(f"--sampler {s!r}: the filter is one of {', '.join(FILTERS)}, the wrap one of {', '.join(WRAPS)}")
        states[n] = (f, w)
    wh = None
    if size:
        try:
            w_, h_ = (int(x) for x in size.lower().split("x"))
        except ValueError:
            raise LutaoError(f"--size {size!r}: write WIDTHxHEIGHT, e.g. 320x180") from None
        if not (1 <= w_ <= 8192 and 1 <= h_ <= 8192):
            raise LutaoError(f"--size {size}: each side is 1..8192")
        wh = (w_, h_)
    if mesh is not None and not mesh.strip():
        raise LutaoError("--mesh is empty: give grid, quad or a Wavefront .obj file")
    return Given(images, values, states, wh, mesh)


def read_image(path: Path) -> tuple[np.ndarray, int]:
    """(H, W, 4) with row 0 = bottom, as a texture is uploaded: uint8 for 8-bit files (UNORM),
    float16 otherwise; a missing alpha is 1. With the file's channel count (a golden image of RGB
    only is judged on RGB)."""
    from ..stages.artifacts import read_pixels
    if not path.is_file():
        raise LutaoError(f"{path}: no such image file")
    a, nchannels = read_pixels(path, keep_uint8=True)
    eight = a.dtype == np.uint8
    a = a[..., None] if a.ndim == 2 else a
    if a.shape[2] > 4:
        a = a[..., :4]
    if not eight and not np.all(np.isfinite(a.astype(np.float16))):
        raise LutaoError(f"{path}: holds NaN, infinity or values beyond half float's 65504 (float images go up as "
                         "RGBA16F)")
    c = a.shape[2]
    if c < 4:
        one = 255 if eight else 1.0
        grey = np.repeat(a[..., :1], 3, axis=2) if c in (1, 2) else a[..., :3]
        alpha = a[..., 1:2] if c == 2 else np.full((*a.shape[:2], 1), one, dtype=a.dtype)
        a = np.concatenate([grey, alpha], axis=2)
    # Float images go up as RGBA16F: the float format every runtime here filters (WebGPU cannot
    # filter rgba32float), so every target samples the same texels.
    return np.ascontiguousarray(a[::-1].astype(np.uint8 if eight else np.float16)), {1: 3, 2: 4, 3: 3}.get(nchannels, 4)


# How many images each texture kind takes (None: any number, at least one).
_IMAGES = {"Texture2D": 1, "TextureCube": 6, "Texture2DArray": None, "Texture3D": None}
_ONE_OF = {"Texture2D": "one image", "TextureCube": "six images, its faces +X,-X,+Y,-Y,+Z,-Z",
           "Texture2DArray": "its layers' images in order", "Texture3D": "its slices' images in order (front, w = 0, first)"}


def texture_kinds(drawables: list[Drawable]) -> dict[str, str]:
    """Texture name -> the kind every program samples it as (two kinds under one name is refused:
    one --input cannot be both)."""
    kinds: dict[str, str] = {}
    for d in drawables:
        for t, k in d.texture_kinds.items():
            if kinds.setdefault(t, k) != k:
                raise LutaoError(f"texture {t} is a {kinds[t]} in one program and a {k} in {d.file}; give the "
                                 "textures of different kinds different names")
    return kinds


def read_stack(name: str, kind: str, paths: tuple[Path, ...]) -> np.ndarray:
    """The image(s) of texture `name` as TextureInput takes a `kind`: (H, W, 4), or (N, H, W, 4)
    with every image the same size and storage (a cube's faces square, each top row first)."""
    want = _IMAGES.get(kind, 1)
    if want is not None and len(paths) != want:
        raise LutaoError(f"--input {name}: {len(paths)} image(s), but {name} is a {kind}: give {_ONE_OF[kind]}"
                         + (", comma-separated" if want != 1 else ""))
    arrays = [read_image(p)[0] for p in paths]
    if kind == "Texture2D":
        return arrays[0]
    for p, a in zip(paths, arrays, strict=True):
        if a.shape != arrays[0].shape or a.dtype != arrays[0].dtype:
            raise LutaoError(f"--input {name}: {p} is {a.shape[1]}x{a.shape[0]} {a.dtype}, {paths[0]} "
                             f"{arrays[0].shape[1]}x{arrays[0].shape[0]} {arrays[0].dtype}; a {kind}'s images are "
                             "one size and one storage (8-bit or float)")
    if kind == "TextureCube":
        if arrays[0].shape[0] != arrays[0].shape[1]:
            raise LutaoError(f"--input {name}: a cube's faces are square; {paths[0]} is "
                             f"{arrays[0].shape[1]}x{arrays[0].shape[0]}")
        # read_image puts row 0 at the bottom (a 2D texture's v = 0); a cube face's t = 0 is its
        # image's top row in GL, Vulkan and D3D alike.
        arrays = [a[::-1] for a in arrays]
    return np.ascontiguousarray(np.stack(arrays))


def _by_member(given: Given, members: set[str] | frozenset[str]) -> None:
    """Each --uniform by the member it sets: a struct's member by its path (`key.colour`), and any
    longer name a target's code gives it (`_Scene.key.colour`, `_Globals.Exposure`) by its tail."""
    for name in list(given.uniforms):
        if name not in members:
            tail = next((m for m in sorted(members, key=len, reverse=True) if name.endswith("." + m)), None)
            if tail is not None and tail not in given.uniforms:
                given.uniforms[tail] = given.uniforms.pop(name)


def check_against(given: Given, drawables: list[Drawable], vertex_uniforms: frozenset[str] = frozenset()) -> None:
    """Every texture a program samples has an image; every --input, --uniform and --sampler is read
    by some program (a typo is not silently ignored). The fragment programs are drawn with lutao's
    own vertex stage, so a uniform only a vertex stage of the build reads (a pair's `_MVP`) is
    accepted and not demanded."""
    textures = {t for d in drawables for t, _ in d.pairs}
    members = {u.member for d in drawables for u in d.program.frag.uniforms}
    # A pair's vertex stage is drawn: what it reads is demanded, as the fragment stage's is.
    pair_members = {u.member for d in drawables if d.vertex_file for u in d.program.vert.uniforms}
    members |= pair_members
    samplers = {s for d in drawables for s in d.samplers} | {s for d in drawables for _, s in d.pairs if s}
    _by_member(given, members | vertex_uniforms)
    # An unknown name first: `--input Scene=...` for a texture called Src is a typo, not a missing Src.
    unknown = sorted(set(given.images) - textures)
    if unknown:
        raise LutaoError(f"--input {', '.join(unknown)}: no program has a texture of "
                         f"{'that name' if len(unknown) == 1 else 'those names'} (their textures: "
                         f"{', '.join(sorted(textures)) or 'none'})")
    missing = sorted(textures - set(given.images))
    if missing:
        raise LutaoError(f"the programs sample {', '.join(missing)}: give " +
                         " ".join(f"--input {m}=IMAGE" for m in missing))
    for flag, names, known in (("--uniform", given.uniforms, members | vertex_uniforms),
                               ("--sampler", given.samplers, samplers)):
        extra = sorted(set(names) - known)
        if extra:
            raise LutaoError(f"{flag} {', '.join(extra)}: no program reads it (they read: {', '.join(sorted(known)) or 'none'})")
    wrong = _wrong_values(given, drawables)
    if wrong:
        # Every wrong uniform at once: one run to fix them all, not one per uniform.
        raise LutaoError("\n".join(wrong) if len(wrong) == 1 else
                         f"{len(wrong)} uniforms are given wrong values:\n" + "\n".join(f"  {w}" for w in wrong))
    # A struct or block member is demanded only where the code reads it (`_Globals._MVP`): HLSL's
    # $Globals carries every loose global into each stage, read there or not.
    used = {u.member for d in drawables for st, src in ((d.program.frag, d.program.frag_src),
                                                          *(((d.program.vert, d.program.vert_src),) if d.vertex_file else ()))
            for u in st.uniforms
            if (d.glsl and u.name == u.member and not st.uniform_block)     # a plain GL uniform
            or re.search(rf"\.{re.escape(u.name.rsplit('.', 1)[-1])}\b", src)}
    unset = sorted((members & used) - set(given.uniforms))
    if unset:
        raise LutaoError(f"the programs read the uniforms {', '.join(unset)}: give " +
                         " ".join(f"--uniform {u}={_values_of(u, drawables)}" for u in unset))


def _values_of(member: str, drawables: list[Drawable]) -> str:
    """How many values --uniform MEMBER takes, as the message asking for it writes them: `V,V,V`,
    or `V,...(16 values, row after row)` for an array or a matrix."""
    u = next((u for d in drawables for u in [*d.program.frag.uniforms, *(d.program.vert.uniforms if d.vertex_file else [])]
              if u.member == member and u.values is not None), None)
    if u is None or u.values <= 4:
        return ",".join(["V"] * (u.values if u else 1))
    how = [f"{u.values} values"] + (["element by element"] if u.count else []) + (["row after row"] if u.matrix_order else [])
    return f"V,...({', '.join(how)})"


def _wrong_values(given: Given, drawables: list[Drawable]) -> list[str]:
    """One line per --uniform whose values the shader cannot take (a count that is not the type's,
    a fraction for an int), each said once however many programs read it."""
    wrong: dict[str, str] = {}
    for d in drawables:
        for u in [*d.program.frag.uniforms, *(d.program.vert.uniforms if d.vertex_file else [])]:
            n = u.values
            if n is None:
                raise LutaoError(f"{d.file}: uniform {u.name} is a {u.type}; lutao matrix sets scalar and vector "
                                 "uniforms (float, int, uint, bool, their vectors, square or row_major matrices, and "
                                 "arrays of them), not structs yet")
            vals = given.uniforms.get(u.member)
            if vals is None or u.member in wrong:
                continue
            what = f"{u.type}[{u.count}]" if u.count else u.type
            if len(vals) != n:
                wrong[u.member] = (f"--uniform {u.member}: {len(vals)} value(s), but the shader's {u.member} is a "
                                   f"{what} of {n}: give {u.member}=" + ",".join(["V"] * n)
                                   + (" (element by element)" if u.count else "")
                                   + (" (row after row, as HLSL's matrix constructor takes them)" if u.matrix_order else ""))
            # The types the upload casts to int (runners.common.INT_TYPES): a fraction would be cut there,
            # unlike what results.json says.
            elif u.type.startswith(INT_TYPES) and any(v != int(v) for v in vals):
                wrong[u.member] = (f"--uniform {u.member}={','.join(f'{v:g}' for v in vals)}: the shader's "
                                   f"{u.member} is a {what}; give whole numbers")
    return [wrong[k] for k in sorted(wrong)]


def blackened(di: DrawInputs) -> DrawInputs:
    """The same draw with every texture's texels zero (the unbound-texture twin of judge.degenerate)."""
    import dataclasses
    return dataclasses.replace(di, textures={n: dataclasses.replace(t, data=np.zeros_like(t.data),
                                                                 levels=[np.zeros_like(v) for v in t.levels] if t.levels else None)
                                             for n, t in di.textures.items()})


def attributes(d: Drawable, mesh: Mesh, shift: tuple[float, float] = (0.0, 0.0)) -> list[Attribute] | None:
    """A pair's vertex inputs from the mesh, by semantic (None: lutao's own vertex stage draws it).
    `shift` moves the mesh by that much of the output's width and height (the spread's draws)."""
    if d.vertex_file is None:
        return None
    m = mesh.jittered(2 * shift[0], 2 * shift[1]) if shift != (0.0, 0.0) else mesh
    return [Attribute(name, loc, m.attribute(sem, width, str(d.vertex_file))) for name, loc, sem, width in d.vertex_inputs]


def draw_inputs(d: Drawable, given: Given, images: dict[str, np.ndarray], paired: dict[str, str],
                mesh: Mesh | None = None) -> DrawInputs:
    """One program's inputs. `paired`: texture -> the one sampler the other targets sample it with,
    for programs whose sampler is not named (naga's GLSL combines them by the texture's binding).
    `mesh`: what a vertex + fragment pair is drawn with."""
    if given.size:
        w, h = given.size
    elif images:
        h, w = images[sorted(images)[0]].shape[-3:-1]
    else:
        raise LutaoError("the programs sample no texture, so no image gives the output's size: give --size WxH")
    textures = {}
    for tex, named in d.pairs:
        smp = named or paired.get(tex)
        f, wrap = given.samplers.get(smp, DEFAULT_SAMPLER) if smp else DEFAULT_SAMPLER
        textures[f"{tex}|{named}" if d.glsl else tex] = TextureInput(images[tex], filter=f, wrap=wrap,
                                                                     kind=d.texture_kinds.get(tex, "Texture2D"))
    values: dict[str, float | tuple[float, ...]] = {}
    for u in [*d.program.frag.uniforms, *(d.program.vert.uniforms if d.vertex_file else [])]:
        if u.member not in given.uniforms:
            continue      # a member this stage carries but never reads (check_against): left zero
        v = given.uniforms[u.member]
        cast = [int(x) for x in v] if u.type.startswith(INT_TYPES) else list(v)
        values[u.member] = cast[0] if len(cast) == 1 else tuple(cast)
    return DrawInputs(w, h, textures, values, dict(given.samplers),
                      attributes(d, mesh) if mesh is not None and d.vertex_file else None)


components = reflection_components   # one rule for a type's value count: toolchain/reflection.py

