"""The packages' public names: what crosses a package boundary is what the package exports.

Rules, checked on the source (the AST), not by convention:
- library code (``warehouse_gen``, ``labels``, ``raytrace``) that imports from another package
  imports from the package itself (``from labels import ...``, ``from warehouse_gen.store
  import ...``), never from a module inside it, and only names the package lists in
  ``__all__``; the top-level modules of ``warehouse_gen`` (the loader, the label scene, ...)
  are its public surface (docs/architecture.md);
- nothing outside a package imports an underscore name from it;
- tests and benchmarks follow the same rules, except the white-box ones below, which test or
  time a module's internals against its reference and may import that module directly.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("warehouse_gen", "labels", "raytrace")

#: Test and benchmark modules that reach into a package's modules, and why.
WHITE_BOX = {
    # the physics tiers: each stage of a solver against its analytic or published reference
    "tests/test_multipath_physics.py": "knife edges, UTD, photon map, slab tables",
    "tests/test_multipath_scenes.py": "the compiled kernels, surface tables, local mean",
    "tests/test_channel_maps.py": "the channel sums of each mechanism",
    "tests/test_radio_physics.py": "antenna patterns, Fresnel and slab formulas",
    "tests/test_radio_scenes.py": "the threaded stages' float64 sums",
    "tests/test_heat_physics.py": "the heat solver's own unit tests",
    "tests/test_depth_direct.py": "the height-map caster against the depth renderer",
    "tests/test_box_tops.py": "the box-top height maps and sheet heights",
    # the generator's and trainer's parts, each on its own
    "tests/test_diverse_layouts.py": "layout draws and the dataset attributes they record",
    "tests/test_scene_draws.py": "per-scene draws, their channels and verify's draw checks",
    "tests/test_train.py": "models, metrics and checkpoints of the training module",
    "tests/test_train_options.py": "validation carving, devices and resume",
    "tests/test_priors.py": "the priors' metrics",
    # the example scan's own constants and entry point
    "tests/test_scan_import.py": "the example room's dimensions",
    "tests/test_readme.py": "runs the example scan's module as the docs do",
    "tests/test_export_preview.py": "the export marker an import reads back",
    "tests/test_exit_codes.py": "writes the example scan",
    "tests/test_cli.py": "reads the presets file as the command does",
    "bench/bench_sionna.py": "whgen's local mean and receiver slab applied to Sionna's maps",
    "bench/bench_radio.py": "the receiver slab's cover and the final gather's own stream",
    "bench/plot_crosscheck.py": "the same local mean",
    "bench/bench_scenes.py": "the depth conversion it times",
}


def _is_package(module: str) -> bool:
    return (ROOT / module.replace(".", "/") / "__init__.py").is_file()


def _is_module(module: str) -> bool:
    return (ROOT / (module.replace(".", "/") + ".py")).is_file()


def _package_of(module: str) -> str:
    """The package whose boundary ``module`` sits behind: ``labels``, ``raytrace``, or
    ``warehouse_gen.<sub>`` (``warehouse_gen`` for its top-level modules)."""
    parts = module.split(".")
    if parts[0] == "warehouse_gen" and len(parts) > 1 and _is_package(".".join(parts[:2])):
        return ".".join(parts[:2])
    return parts[0]


def _absolute_imports(path: Path):
    """``(line, module, names)`` of every absolute import in ``path`` (``names`` empty for a
    plain ``import module``)."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name, []


def _imports(path: Path):
    """``(line, module, names)`` of every absolute import of our packages in ``path``."""
    for line, module, names in _absolute_imports(path):
        if module.split(".")[0] in PACKAGES:
            yield line, module, names


def _exported(package: str) -> set[str]:
    mod = importlib.import_module(package)
    return set(getattr(mod, "__all__", ()))


def problems(path: Path, white_box: bool) -> list[str]:
    rel = path.relative_to(ROOT).as_posix()
    library = rel.split("/")[0] in PACKAGES
    owner = _package_of(".".join(path.relative_to(ROOT).with_suffix("").parts)) if library else None
    out = []
    for line, module, names in _imports(path):
        if library and _package_of(module) == owner:
            continue  # inside its own package
        where = f"{rel}:{line}"
        private = [n for n in names if n.startswith("_") and not n.startswith("__")]
        if private:
            out.append(f"{where}: imports {', '.join(private)} from {module}")
        if not _is_package(module):
            public_module = module.count(".") == 1 and module.startswith("warehouse_gen.")
            if not (public_module or white_box):
                package = module.rsplit(".", 1)[0]
                out.append(f"{where}: imports the module {module}; import from {package}")
        elif module != "warehouse_gen":
            exported = _exported(module)
            missing = [n for n in names if n not in exported and n != "*"]
            missing = [n for n in missing if not _is_package(f"{module}.{n}")]
            modules = [n for n in missing if _is_module(f"{module}.{n}")]
            if modules and not white_box:
                out.append(f"{where}: imports the modules {', '.join(modules)} of {module}")
            missing = [n for n in missing if n not in modules]
            if missing:
                out.append(f"{where}: {', '.join(missing)} not in {module}.__all__")
    return out


def _sources(*folders):
    return sorted(
        p for f in folders for p in (ROOT / f).rglob("*.py") if "__pycache__" not in p.parts
    )


def test_library_code_imports_only_what_other_packages_export():
    found = [p for f in _sources(*PACKAGES) for p in problems(f, white_box=False)]
    assert not found, "\n".join(found)


def test_tests_and_benchmarks_import_only_exported_names_unless_white_box():
    found = []
    for f in _sources("tests", "bench"):
        found += problems(f, white_box=f.relative_to(ROOT).as_posix() in WHITE_BOX)
    assert not found, "\n".join(found)


def test_every_white_box_module_exists_and_needs_to_be_one():
    """A module on the list that no longer reaches into a package comes off it."""
    for rel in WHITE_BOX:
        path = ROOT / rel
        assert path.is_file(), rel
        assert problems(path, white_box=False), f"{rel} imports only exported names"


@pytest.mark.parametrize(
    "source, expected",
    [
        (
            "from labels.radio.kernels import gather_step\n",
            "imports the module labels.radio.kernels",
        ),
        ("from labels.radio import label_radio, _private\n", "imports _private"),
        (
            "from warehouse_gen.store import not_a_name\n",
            "not_a_name not in warehouse_gen.store.__all__",
        ),
        ("from labels.radio import kernels\n", "imports the modules kernels of labels.radio"),
    ],
)
def test_the_check_finds_each_kind_of_breach(tmp_path, monkeypatch, source, expected):
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    (tmp_path / "warehouse_gen" / "cli").mkdir(parents=True)
    for pkg in (
        "warehouse_gen",
        "warehouse_gen/cli",
        "warehouse_gen/store",
        "labels",
        "labels/radio",
    ):
        (tmp_path / pkg).mkdir(parents=True, exist_ok=True)
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "labels" / "radio" / "kernels.py").write_text("")
    f = tmp_path / "warehouse_gen" / "cli" / "x.py"
    f.write_text(source)
    assert any(expected in p for p in problems(f, white_box=False)), problems(f, white_box=False)


#: Where library code may import what pyproject.toml's ruff config bans (``banned-api``): a
#: per-line ``noqa`` lets ruff pass an import anywhere, this check does not.
BANNED_HOMES = {
    "h5py": ("warehouse_gen/store/", "warehouse_gen/loader.py"),
    "matplotlib": ("warehouse_gen/report/pictures.py",),
    "pickle": (),
}


def banned_imports(path: Path, rel: str) -> list[str]:
    """``rel:line: imports X`` for each import of a banned module outside its homes."""
    out = []
    for line, module, _ in _absolute_imports(path):
        top = module.split(".")[0]
        if top in BANNED_HOMES and not rel.startswith(BANNED_HOMES[top]):  # () matches nothing
            homes = ", ".join(BANNED_HOMES[top]) or "nowhere"
            out.append(f"{rel}:{line}: imports {top} (allowed in {homes})")
    return out


def test_banned_modules_are_imported_only_in_their_homes():
    import tomllib

    ruff = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["ruff"]["lint"]
    assert set(ruff["flake8-tidy-imports"]["banned-api"]) == set(BANNED_HOMES)
    found = [
        p for f in _sources(*PACKAGES) for p in banned_imports(f, f.relative_to(ROOT).as_posix())
    ]
    assert not found, "\n".join(found)


@pytest.mark.parametrize(
    "rel, source, home",
    [
        ("labels/radio/sbr.py", "import h5py  # noqa: TID251\n", "warehouse_gen/store/reader.py"),
        ("warehouse_gen/pipeline/x.py", "from h5py import File\n", "warehouse_gen/loader.py"),
        (
            "warehouse_gen/cli/x.py",
            "def f():\n    import matplotlib.pyplot as plt\n",
            "warehouse_gen/report/pictures.py",
        ),  # fmt: skip
        ("warehouse_gen/store/x.py", "import pickle\n", None),
    ],
)
def test_the_banned_import_check_finds_each_breach(tmp_path, rel, source, home):
    """Each banned import outside its homes is found, a noqa comment or not; in a home it
    is not (pickle has none)."""
    f = tmp_path / "x.py"
    f.write_text(source)
    assert banned_imports(f, rel), source
    if home is not None:
        assert not banned_imports(f, home), source
