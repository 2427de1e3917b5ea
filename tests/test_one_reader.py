"""One reader of manifest files (issue 30, item 1): lutao's catalog build and a user's build
(`lutao build --shader`) both load through toolchain.reflection.read_manifest into StageReflection,
the user's emitted entries converted in one place (reflection.from_emitted), and a malformed entry
of either form is one error naming the file."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from harness import programs, targets
from harness.conformance import programs as conformance_programs
from harness.errors import LutaoError
from harness.toolchain.reflection import StageReflection, components, load_manifest, read_manifest

from .checkout import REPO_ROOT
from .test_hardening import run

SHADER = REPO_ROOT / "hlsl_src" / "ao_composite.hlsl"    # a catalog shader: two textures, one float4


@pytest.fixture(scope="module")
def user_build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """ao_composite (its default variant) built as a user's shader would be: `lutao build --shader`."""
    from harness.cli import main
    out = tmp_path_factory.mktemp("one-reader") / "b"
    assert main(["build", "--shader", str(SHADER), "--out", str(out)]) == 0
    return out


def _meaning(st: StageReflection) -> dict:
    """What a stage says that the runners act on, in terms both forms share: each uniform by its
    HLSL name with its offset, value count and array layout, the block's size, each texture's HLSL
    name at its unit or binding, the fragment inputs' count."""
    return {"uniforms": {u.member: (u.offset, components(u.type), u.count, u.stride) for u in st.uniforms},
            "block_size": st.uniform_block_size, "struct": st.uniform_struct,
            "block": st.uniform_block is not None,
            "textures": sorted((t.hlsl_name, t.unit) for t in st.textures), "inputs": len(st.inputs)}


def test_a_users_build_and_the_catalog_read_through_one_reader_with_equal_meanings(user_build: Path) -> None:
    man = {f: read_manifest(user_build / f / "manifest.json") for f in targets.folders()
           if (user_build / f / "manifest.json").is_file()}
    assert man and all(m.user for m in man.values())
    compared = set()
    for folder, m in man.items():
        catalog = read_manifest(REPO_ROOT / folder / "manifest.json")
        assert not catalog.user and not catalog.refused
        for name, st in m.stages.items():
            assert isinstance(st, StageReflection) and st.sha256 == m.entries[name]["sha256"]
            own = Path(targets.get(st.target).output_name("ao_composite", "default", "frag")).name
            assert _meaning(st) == _meaning(catalog.stages[own]), (st.target, _meaning(st), _meaning(catalog.stages[own]))
            compared.add(st.target)
        # load_manifest is the same reader: a user's build is no longer refused.
        assert load_manifest(m.path).keys() == m.stages.keys()
    assert {"es100", "es300", "wgsl"} <= compared
    # The conformance loader draws what the one reader read.
    drawn = {d.target: d for d in conformance_programs.load(user_build, ["gl", "wgpu"])}
    for t, d in drawn.items():
        f = targets.get(t).folder
        assert d.program.frag.uniforms == man[f].stages[d.file.name].uniforms


def test_a_loader_of_lutaos_programs_names_what_a_users_build_lacks(user_build: Path) -> None:
    assert programs.stages("es300", user_build)      # it reads
    with pytest.raises(LutaoError) as e:
        programs.load("ao_composite", "default", "es300", user_build)
    msg = str(e.value)
    assert "`lutao build --shader` build of your own shaders" in msg and "ao_composite.default" in msg
    assert "lutao build --out DIR" in msg and f"lutao matrix --programs {user_build}" in msg


@pytest.mark.parametrize("form", ["user", "catalog"])
def test_a_malformed_entry_in_either_form_is_one_error_naming_the_file(form: str, user_build: Path,
                                                                       tmp_path: Path, capsys) -> None:
    root = tmp_path / form
    if form == "user":
        shutil.copytree(user_build, root)
    else:
        for f in targets.folders():
            shutil.copytree(REPO_ROOT / f, root / f)
    path = root / "glsl_es" / "manifest.json"
    data = json.loads(path.read_text())
    name = sorted(data["stages"])[0]
    del data["stages"][name]["target"]
    path.write_text(json.dumps(data))
    with pytest.raises(LutaoError) as e:
        read_manifest(path)
    msg = str(e.value)
    assert str(path) in msg and f"stage {name}" in msg and "'target'" in msg and "lutao build" in msg
    # Every loader says the same: the conformance run's, the catalog's, `lutao cost --root`'s.
    loader = ((lambda: conformance_programs.load(root)) if form == "user"
              else (lambda: programs.stages("es300", root)))
    with pytest.raises(LutaoError) as e2:
        loader()
    assert str(e2.value) == msg
    code, _, err = run(capsys, "cost", "--root", root, "--out", tmp_path / "cost")
    assert code == 2 and str(path) in err and "Traceback" not in err


def test_the_catalogs_stages_are_the_emitted_reflection_with_the_catalogs_own_facts(tmp_path: Path) -> None:
    """Issue 30 (b): no generator reflects on its own; a catalog stage is the emitted program's
    reflection (reflect_emitted, as a user's build records it) with the catalog's facts on top
    (reflection.catalog_stage), and it is what the committed manifests say, byte for byte
    (`lutao build --check` checks every stage). ao_upsample's textures are declared in the text in
    another order than the module binds them: its GL units follow the module."""
    from harness.toolchain import build
    from harness.toolchain.back import GENERATORS
    assert not any(hasattr(cls, "reflect") for cls in GENERATORS.values())
    res = build.build(tmp_path / "out", variants=["ao_upsample.default", "ao_composite.default"], use_cache=False)
    assert {o.key.split(".")[-1] for o in res.outputs} >= {"es100", "es300", "es300-naga", "wgsl"}
    for o in res.outputs:
        folder, name = o.rel.split("/")
        assert o.reflection == read_manifest(REPO_ROOT / folder / "manifest.json").entries[name], o.rel
