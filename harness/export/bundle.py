"""What every engine bundle shares: the programs it ships (sources + their contract entries), the baked
LUT and noise as files, and writing it all atomically. Each engine's generator (webgl.py, webgpu.py,
threejs.py, babylonjs.py, unity.py) picks targets and adds its own files on top."""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import lutgen

from .. import assets, targets
from ..errors import LutaoError, writing
from ..files import ready_out
from ..toolchain import contract
from ..toolchain.variants import Variant, catalog

WEB = Path(__file__).parent / "web"
# What each AO variant a user may export costs, as measured (bench/choices.py writes it).
CHOICES = Path(__file__).with_name("choices.json")
# The passes a bundle ships beside the chosen SSAO program: the blur that follows it and the
# G-buffer encoder that makes its input from an engine's depth and normals.
COMPANIONS = ("ssao_blur", "gbuffer_encode", "gbuffer_encode.from_depth", "ssao_upsample", "ao_composite")
# The same for engines whose textures are top row first (WebGPU).
FLIPPED_COMPANIONS = ("gbuffer_encode.flipped", "gbuffer_encode.from_depth_flipped", "ao_composite.flipped")
# Every bundle carries this file, so a re-export may replace a folder only lutao wrote (a Unity
# bundle has no contract.json to tell it by).
MARKER = ".lutao-bundle"


@dataclass
class Bundle:
    engine: str
    ssao: str                                   # shader[.variant] of the SSAO pass
    lut_encoding: str | None
    files: dict[str, str | bytes] = field(default_factory=dict)
    programs: dict[str, dict] = field(default_factory=dict)
    lut: dict | None = None

    def add(self, name: str, content: str | bytes) -> None:
        self.files[name] = content


def split(name: str) -> tuple[str, str]:
    shader, _, variant = name.partition(".")
    return shader, variant or "default"


# The AO programs a bundle may ship (the companions are not an AO pass).
AO_SHADERS = ("ssao_lut", "ssao_reflect", "hbao", "gtao")


def check_program(name: str) -> tuple[str, str]:
    shader, variant = split(name)
    sh = catalog().get(shader)
    # "hbao." would export hbao.default under a name that is not its own.
    if sh is None or variant not in sh.variants or name.endswith("."):
        valid = ", ".join(f"{s}.{v}" if v != "default" else s for s in AO_SHADERS if s in catalog()
                          for v in catalog()[s].variants)
        raise LutaoError(f"unknown variant {name!r}; valid: {valid}")
    return shader, variant


def add_programs(b: Bundle, target: str, names: list[str], folder: str = "shaders") -> None:
    """Each program's two stages and its contract entry, for `target`, from the committed manifests."""
    t = targets.get(target)
    man = json.loads((assets.ROOT / t.folder / "manifest.json").read_text())
    for name in names:
        shader, variant = split(name)
        key = contract.program_key(shader, variant, target)
        if key not in man["programs"]:
            continue   # a companion this target does not have
        p = json.loads(json.dumps(man["programs"][key]))
        for stage in ("vertex", "fragment"):
            f = p["stages"][stage]["file"]
            b.add(f"{folder}/{f}", (assets.ROOT / t.folder / f).read_text())
            p["stages"][stage]["file"] = f"{folder}/{f}"
        b.programs[key] = p


def add_lut(b: Bundle, samples: int, noise_size: int, seed: int = 0) -> None:
    """The LUT for the SSAO variant as the exact bytes to upload (row 0 = bottom) and as an image."""
    if b.lut_encoding is None:
        return
    fmt = "rgba16f" if lutgen.ENCODINGS[b.lut_encoding].shader_decode == "signed" else "rgba8"
    lut = lutgen.bake_lut(lutgen.noise_texture(noise_size, seed), lutgen.shader_kernel(samples), b.lut_encoding)
    stored = lutgen.to_storage(lut, fmt)
    data = stored.astype(np.float16) if fmt == "rgba16f" else np.asarray(stored).astype(np.uint8)
    h, w = data.shape[:2]
    b.add("lut.bin", np.ascontiguousarray(data).tobytes())
    with tempfile.TemporaryDirectory() as tmp:
        ext = lutgen.suffix_for(fmt)
        meta = {"encoding": b.lut_encoding, "noise_seed": seed, "noise_size": noise_size, "samples": samples}
        path = lutgen.write(Path(tmp) / f"lut{ext}", lut, fmt, meta)
        b.add(f"lut{ext}", path.read_bytes())
    b.lut = {"file": "lut.bin", "image": f"lut{lutgen.suffix_for(fmt)}", "width": w, "height": h, "format": fmt,
             "dtype": "float16" if fmt == "rgba16f" else "uint8", "encoding": b.lut_encoding, "samples": samples,
             "noise_size": noise_size, "noise_seed": seed, "row_order": "bottom-up (row 0 = bottom)"}


def add_noise(b: Bundle) -> None:
    """The noise texture the bundle's ssao program reads (its variant's, variants.toml `noise`: the
    paper's random one for the paper's programs, the rotation tile for hbao), RGB8 bytes, row 0 = bottom."""
    shader, variant = split(b.ssao)
    b.add("noise.bin", catalog()[shader].variants[variant].noise_bytes().tobytes())


def contract_json(b: Bundle) -> str:
    names = {p["shader"] + ("" if p["variant"] == "default" else "." + p["variant"]) for p in b.programs.values()}
    pipes = [p for p in contract.pipelines() if all(x["program"] in names for x in p["passes"])]
    shader, variant = split(b.ssao)
    kind, n, period, encoding = catalog()[shader].variants[variant].noise_texture
    noise = {"file": "noise.bin", "width": n, "height": n, "format": "rgb8", "row_order": "bottom-up (row 0 = bottom)",
             "kind": kind}
    if kind != "paper":
        noise |= {"period_turns": period, "encoding": encoding}
    return json.dumps({"manifest_version": contract.MANIFEST_VERSION, "engine": b.engine, "ssao": b.ssao,
                       "programs": b.programs, "pipelines": pipes, "lut": b.lut, "effect": contract.effect(),
                       "noise": noise},
                      indent=1, sort_keys=True) + "\n"


def web(b: Bundle, v: Variant, targets_: tuple[str, ...], module: str, demo: str | None = None) -> None:
    """What every web bundle holds: the programs for its targets, LUT, noise, the engine's module with
    the shared loader and uniform formulas, the demo (if the engine has one) and contract.json. The
    contract is written last, once every program is in."""
    for t in targets_:
        add_programs(b, t, [b.ssao, *COMPANIONS, *(FLIPPED_COMPANIONS if t == "wgsl" else ())])
    add_lut(b, v.samples, v.noise_size)
    add_noise(b)
    copy_web(b, module, "lutao-uniforms.js", "lutao-bundle.js", "lutao-effect.js")
    if demo:
        b.add("demo.html", (WEB / demo).read_text())


def variants_lines(b: Bundle) -> str:
    """One README line per AO variant a user may pick: its accuracy and time, as measured (choices.json)."""
    data = json.loads(CHOICES.read_text())
    rows = [f"  `{c['variant']}`{' (this bundle)' if c['variant'] == b.ssao else ''}: {c['summary']}"
            for c in data["choices"]]
    return "- VARIANTS (" + data["measured"] + "; the same programs in every engine):\n" + "\n".join(rows)


def copy_web(b: Bundle, *names: str) -> None:
    """Each module, with its TypeScript declarations where it has them."""
    for n in names:
        b.add(n, (WEB / n).read_text())
        d = WEB / n.replace(".js", ".d.ts")
        if n.endswith(".js") and d.is_file():
            b.add(d.name, d.read_text())


def package_json(b: Bundle, name: str, module: str, peers: dict[str, str] | None = None,
                 more: dict[str, str] | None = None) -> str:
    """The bundle as an npm package: its modules as exports with their types, the engine it was tested
    with as a peer dependency (that minor version only), every file it loads at run time. `more`: other
    entry modules, export path -> file (Babylon's script-tag build)."""
    from importlib.metadata import version
    types = module.replace(".js", ".d.ts")
    exports = {".": {"types": f"./{types}", "default": f"./{module}"}}
    for sub in ("lutao-bundle.js", "lutao-effect.js", "lutao-uniforms.js"):
        exports[f"./{sub[6:-3]}"] = {"types": f"./{sub.replace('.js', '.d.ts')}", "default": f"./{sub}"}
    for path, sub in (more or {}).items():
        exports[path] = {"types": f"./{sub.replace('.js', '.d.ts')}", "default": f"./{sub}"}
    exports["./contract.json"] = "./contract.json"
    files = sorted({n.split("/")[0] + ("/" if "/" in n else "") for n in b.files if n != MARKER} | {"contract.json", "README.md"})
    pkg = {"name": name, "version": version("lutao"), "description": f"lutao's AO ({b.ssao}) for {b.engine}, exported by "
           "`lutao export`: the programs, their contract, the noise (and LUT) and the glue", "license": "MIT",
           "type": "module", "main": f"./{module}", "types": f"./{types}", "exports": exports, "files": files,
           "sideEffects": False}
    if peers:
        pkg["peerDependencies"] = peers
    return json.dumps(pkg, indent=1) + "\n"


def _sha256(content: str | bytes) -> str:
    return hashlib.sha256(content if isinstance(content, bytes) else content.encode()).hexdigest()


# A marker line after the first: `SHA256  PATH` (sha256sum's form: what lutao wrote there), or a
# bare PATH (the marker itself, and markers written before the hashes).
_HASHED = re.compile(r"^([0-9a-f]{64})  (.+)$")


def _owned(out: Path) -> dict[str, str | None]:
    """The files an earlier export put in `out`, as its marker lists them (after its first line),
    each with the sha256 of what lutao wrote (None where the marker has none): paths inside the
    bundle only. A re-export removes what the marker lists, so a line that names anything else
    (absolute, `..`, through a link out of the folder) refuses the export, as pip's RECORD and npm's
    rules do: a tool removes only what it created, recorded relative to its folder."""
    marker = out / MARKER
    try:
        lines = marker.read_bytes().decode("utf-8", errors="replace").splitlines()
    except OSError:
        return {}
    inside = out.resolve()
    owned: dict[str, str | None] = {}
    for n, ln in enumerate(lines[1:], 2):
        rel, digest = ln.strip(), None
        if not rel:
            continue
        if m := _HASHED.match(rel):
            digest, rel = m.group(1), m.group(2).strip()
        p = Path(rel)
        if p.is_absolute() or ".." in p.parts or not (out / p).parent.resolve().is_relative_to(inside):
            raise LutaoError(f"{marker}:{n}: {rel!r} is not a file inside the bundle; the marker lists only the "
                             "bundle's own files (a re-export removes them): delete that line, or export into an "
                             "empty folder")
        owned[p.as_posix()] = digest
    return owned


def _edited(out: Path, owned: dict[str, str | None]) -> list[str]:
    """The files lutao wrote into `out` whose content changed since (a hand edit a re-export would
    replace or remove): each file the marker records a sha256 for that differs now."""
    changed = []
    for rel, digest in sorted(owned.items()):
        p = out / rel
        if digest is None or not p.is_file() or p.is_symlink():
            continue
        try:
            now = hashlib.sha256(p.read_bytes()).hexdigest()
        except OSError:
            continue
        if now != digest:
            changed.append(rel)
    return changed


@contextmanager
def _locked(out: Path) -> Iterator[None]:
    """One export per folder at once: an exclusive flock on the folder itself (released by the kernel
    when its holder dies, as lutao matrix's OutLock; no lock file is left in a bundle that ships)."""
    fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise LutaoError(f"{out}: another lutao export is writing this folder; wait for it to finish, or use "
                             "another --out") from None
        yield
    finally:
        os.close(fd)


def write(b: Bundle, out: Path, force: bool = False) -> list[Path]:
    """Every file of the bundle under `out`, each staged beside it and renamed into place; a file the
    user added to the folder is never touched, and only files an earlier export of this folder owned
    (its marker lists them) are removed when the new bundle no longer has them."""
    ready_out(out)      # a file, a link loop, a read-only folder: named before anything is staged
    with _locked(out), writing(out):
        _write_locked(b, out, force)
    return [out / n for n in sorted(b.files)]


def _write_locked(b: Bundle, out: Path, force: bool) -> None:
    if any(out.iterdir()) and not force and not (out / MARKER).is_file():
        raise LutaoError(f"{out} is not empty and holds no lutao bundle; choose an empty folder, or pass --force "
                         "to add the bundle's files beside what is there (a file of yours it would replace is "
                         "refused, nothing else is touched)")
    old = _owned(out)
    names = [*sorted(b.files), MARKER]
    # A file of the user's own (not listed by an earlier export's marker) under a name the bundle
    # writes is never replaced, --force or not.
    theirs = sorted(n for n in names if n not in old and n != MARKER and (out / n).exists())
    if theirs:
        raise LutaoError(f"{out}: the bundle would replace {', '.join(theirs)}, which lutao did not write there; "
                         "move them away, or export into another folder")
    # A file lutao wrote and the user edited since is theirs now: a re-export would replace or remove
    # the edit, so it is refused by name, --force or not (--force only lets a bundle in beside files).
    edited = _edited(out, old)
    if edited:
        raise LutaoError(f"{out}: {', '.join(edited)} changed since lutao exported it (its sha256 in {MARKER} "
                         "differs); a re-export would replace your edit: copy it elsewhere and delete the file "
                         "(lutao then writes it anew), or export into another folder; --force does not replace "
                         "an edited file either")
    b.add(MARKER, f"lutao export --engine {b.engine} --variant {b.ssao}\n"
          + "".join(f"{_sha256(b.files[n])}  {n}\n" for n in names if n != MARKER) + f"{MARKER}\n")
    stage = Path(tempfile.mkdtemp(prefix=".lutao-export-", dir=out))
    try:
        for name, content in sorted(b.files.items()):
            p = stage / name
            p.parent.mkdir(parents=True, exist_ok=True)
            with open(p, "wb") as fh:     # staged: renamed into place below
                fh.write(content if isinstance(content, bytes) else content.encode())
                fh.flush()
                os.fsync(fh.fileno())
        # Every file is complete on disk before the first one replaces anything.
        for name in sorted(b.files, key=lambda n: n == MARKER):     # the marker last
            (out / name).parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / name, out / name)
        for name in sorted(set(old) - set(b.files)):
            (out / name).unlink(missing_ok=True)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
