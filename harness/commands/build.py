"""`lutao build` (lutao's catalog package, a [[shader]] package, one --shader file) and `lutao init`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .. import assets
from ..errors import CompileError, LutaoError, writing
from ..files import ready_out


def cmd_build_single(a: argparse.Namespace) -> int:
    from ..toolchain import build as builder
    from ..toolchain import front, variants
    if not a.out:
        raise LutaoError("--shader needs --out DIR: the outputs of a shader of your own go to a folder of your own")
    out = Path(a.out)
    builder.check_out(out)
    defines = variants.parse_defines(a.define or [])
    a.stage = variants.stage_of(Path(a.shader), "main" if a.entry is None else a.entry, a.stage)
    shaders = variants.single_file(Path(a.shader), "main" if a.entry is None else a.entry, a.stage, defines, a.target)
    front.check_entry(Path(a.shader), "main" if a.entry is None else a.entry)
    res = builder.build_package(shaders, out, a.keep_going, use_cache=not a.no_cache, jobs=a.jobs)
    built = sorted(r["target"] for r in res.stages.values())
    if not built:
        # --keep-going with every target refused: nothing to say it built or to check on the drivers.
        print(f"built {Path(a.shader).name} ({a.entry or 'main'}, {a.stage}) for no target", file=sys.stderr)
        return _failed(res.failures)
    print(f"built {Path(a.shader).name} ({a.entry or 'main'}, {a.stage}) for {', '.join(built)} into {out}")
    return _checked(res, out)


def cmd_build_package(a: argparse.Namespace, src: Path) -> int:
    from ..toolchain import build as builder
    from ..toolchain import package
    for flag in ("entry", "define"):
        if getattr(a, flag) not in (None, False, []):
            raise LutaoError(f"--{flag} goes with --shader FILE.hlsl; in a package they are in {src / package.FILE}")
    if not a.out:
        raise LutaoError(f"--src {src} is a shader package: give --out DIR for its outputs")
    out = Path(a.out)
    builder.check_out(out)
    shaders, data = package.load(src)
    if a.target:
        shaders = package.only_targets(shaders, a.target)
    if a.variant:
        shaders = package.only_variants(shaders, a.variant, src / package.FILE)
    res = builder.build_package(shaders, out, a.keep_going, package=data["package"]["name"], use_cache=not a.no_cache,
                                jobs=a.jobs)
    n = sum(len(s.variants) for s in shaders.values())
    print(f"built {len(res.stages)} programs ({len(shaders)} shaders, {n} variants) of {src / package.FILE} into {out}")
    return _checked(res, out)


def _checked(res, out: Path) -> int:
    """A package's written manifests against this machine's drivers; exit 4 when a target failed (--keep-going)."""
    if _on_drivers(out):
        print("manifests checked against the drivers: GL programs linked, WGSL bind groups built")
    return _failed(res.failures)


def _failed(failures: dict[str, str]) -> int:
    """Each target that did not build (--keep-going), one line each; exit 4 if any."""
    from ..toolchain.write import summary
    for key, msg in failures.items():
        print(f"lutao build: {key} failed: {summary(msg)}", file=sys.stderr)
    return 4 if failures else 0


def _on_drivers(out: Path, only: set[str] | None = None) -> bool:
    """The one check of every way in (driver_check.check): each manifest entry against its program's
    text and this machine's drivers, each pair linked; False where no driver is here to ask. A
    mismatch fails the build (exit 4) with the files written: each target built and validated on its
    own, and the rows say what is wrong."""
    from ..errors import RendererUnavailable
    from ..toolchain import driver_check
    notes: list[str] = []
    try:
        problems = driver_check.check(out, notes, only)
    except RendererUnavailable as e:
        print(f"manifests not checked against a driver here: {e}")
        return False
    for n in notes:
        print(n)
    if problems:
        raise CompileError(f"the programs in {out} are written, but they disagree with the drivers (fix the "
                           "shaders and build again):\n" + "\n".join(problems))
    return True


def cmd_build(a: argparse.Namespace) -> int:
    from ..toolchain.build import build
    if a.shader and a.src:
        raise LutaoError("--shader FILE.hlsl and --src DIR are two ways to name what to build: give one of them")
    if getattr(a, "check", False):
        return cmd_build_check(a)
    if a.shader:
        return cmd_build_single(a)
    from ..toolchain import package
    src = Path(a.src) if a.src else assets.path("hlsl_src")
    if (src / package.FILE).is_dir():
        raise LutaoError(f"--src {src}: its {package.FILE} is a folder; it must be the package's TOML file "
                         f"(`lutao init` writes one into an empty folder)")
    if not (src / package.FILE).is_file():
        hint = (f"; a folder in lutao's own form (a variants.toml) becomes one with a {package.FILE} of "
                f"`[package]` name, catalog = \"variants.toml\" (as hlsl_src/{package.FILE})"
                if (src / "variants.toml").is_file() else "")
        raise LutaoError(f"--src {src}: no {package.FILE} in it: `lutao init {src}` writes a documented one" + hint)
    files = package.catalog_files(src)
    if files is None:
        return cmd_build_package(a, src)
    for flag in ("entry", "define"):
        if getattr(a, flag) not in (None, False, []):
            raise LutaoError(f"--{flag} goes with --shader FILE.hlsl or a [[shader]] package")
    out = Path(a.out) if a.out else _checkout_for(src)
    t0 = time.perf_counter()
    res = build(out, a.target, a.variant, use_cache=not a.no_cache, jobs=a.jobs,
                src_dir=src, catalog_file=files[0], contract_file=files[1], keep_going=a.keep_going)
    dt = time.perf_counter() - t0
    # What came from the build cache was checked when it was built (the cache is this machine's).
    fresh = {o.rel for o in res.outputs if not o.cached}
    if fresh:
        _on_drivers(out, fresh)
    validators = sorted({c["validator"] for o in res.outputs for c in o.checks if not c.get("skipped")})
    skipped = sorted({f"{c['validator']} ({c['skipped']})" for o in res.outputs for c in o.checks if c.get("skipped")})
    print(f"built {len(res.outputs)} shaders ({res.cached} from cache) into "
          f"{out} in {dt:.2f} s; validated by {', '.join(validators)}"
          + (f"; the {len(fresh)} built now checked against their text, llvmpipe's active uniforms and wgpu's "
             "bind groups" if fresh else "")
          + (f"; skipped: {'; '.join(skipped)}" if skipped else ""))
    return _failed(res.failures)


def cmd_build_check(a: argparse.Namespace) -> int:
    """`lutao build --check`: the build as it would be written, compared file by file with --out
    (the committed outputs; a pre-commit hook's or CI's drift check). Nothing in --out changes."""
    import tempfile

    from ..toolchain import drift
    if a.out:
        committed = Path(a.out)
    elif a.shader or a.src:
        raise LutaoError("--check compares a build with the outputs in --out: give --out DIR (your committed outputs)")
    else:
        committed = _checkout_for(assets.path("hlsl_src"))
    if not committed.is_dir():
        raise LutaoError(f"--out {committed}: no such folder to check; build it first with the same command without --check")
    with tempfile.TemporaryDirectory(prefix="lutao-check-") as tmp:
        fresh = Path(tmp) / "build"
        code = cmd_build(argparse.Namespace(**(vars(a) | {"check": False, "out": str(fresh)})))
        if code != 0:
            return code
        found = drift.compare(fresh, committed)
    for line in found:
        print(line, file=sys.stderr)
    if found:
        print(f"lutao build --check: {len(found)} generated files in {committed} differ from what the build gives; "
              "rebuild with the same command without --check and commit the result", file=sys.stderr)
        return 1
    print(f"lutao build --check: {committed} is what the build gives, byte for byte")
    return 0


def _checkout_for(src: Path) -> Path:
    """Where `lutao build` with no --out writes: lutao's own catalog into the checkout it is
    committed in; anything else, and any installed lutao, needs --out."""
    if assets.REPO_ROOT is not None and src.resolve() == (assets.REPO_ROOT / "hlsl_src").resolve():
        return assets.REPO_ROOT
    raise LutaoError(f"give --out DIR: `lutao build` writes into a checkout only for lutao's own catalog there; "
                     f"{src} is built into a folder you name")


def cmd_init(a: argparse.Namespace) -> int:
    from ..toolchain import package
    if not a.dir.strip():
        # Path("") is the current folder: an empty argument (an unset shell variable) is refused.
        raise LutaoError("the package folder is empty: give a folder, e.g. `lutao init shaders` (`.` for this one)")
    folder = Path(a.dir)
    if folder.is_symlink() and not folder.exists():
        ready_out(folder, "the package folder")     # names a link loop or a link to nothing
    with writing(folder):
        written = package.init(folder)
    print("wrote " + ", ".join(str(p) for p in written) +
          f"; edit {folder / package.FILE}, then: lutao build --src {folder} --out BUILD")
    return 0

