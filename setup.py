"""The one thing pyproject.toml cannot say: lutao's own data folders, which stay at the top of the
repository (hlsl_src/, glsl_es/, wgsl/, schema/, scripts/mesa_tools/), travel in the wheel as package
data under harness/_assets/, where harness.assets finds them through importlib.resources."""

from setuptools import find_packages, setup

ASSETS = ("hlsl_src", "glsl_es", "wgsl", "schema", "scripts/mesa_tools")
asset_packages = {"harness._assets." + a.replace("/", "."): a for a in ASSETS}

setup(
    packages=find_packages(include=["harness", "harness.*"]) + list(asset_packages),
    package_dir=asset_packages,
    package_data={
        # Named folders and suffixes only: harness/export/node_modules (a developer's) must never ship.
        "harness": ["**/*.toml", "scenes/*.toml", "export/*.json", "export/web/*", "runners/browser_page/*",
                    "peers/web/*", "stages/*.json", "toolchain/*.conf", "py.typed"],
        **{p: ["*"] for p in asset_packages},
    },
    exclude_package_data={"harness": ["export/node_modules/**"]},
)
