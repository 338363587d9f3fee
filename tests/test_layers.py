"""The layers import in one direction only (STYLE.md): worlds <- planner <- sim.

Each check runs in a fresh interpreter so that modules other tests imported do not leak in.
"""
from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# package -> top-level modules it must never load (directly or indirectly)
FORBIDDEN = {
    "worlds": {"planner", "sim", "ibso", "pybullet", "matplotlib"},
    "planner": {"sim", "ibso", "pybullet", "matplotlib"},
    "sim": {"ibso", "matplotlib"},
}


def _modules(package: str) -> list[str]:
    pkg_dir = REPO / package
    names = [package]
    for info in pkgutil.walk_packages([str(pkg_dir)], prefix=f"{package}."):
        names.append(info.name)
    return names


def _loaded_after_import(modules: list[str]) -> set[str]:
    code = (f"import sys, importlib; [importlib.import_module(m) for m in {modules!r}]; "
            "print('\\n'.join(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    return set(out.stdout.split())


def _is_command(module: str) -> bool:
    leaf = module.rsplit(".", 1)[-1]
    return leaf == "cli" or leaf.startswith("cli_")


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
@pytest.mark.parametrize("commands", [False, True], ids=["library", "commands"])
def test_layer_imports_only_downward(package, commands):
    modules = [m for m in _modules(package) if _is_command(m) == commands]
    if not modules:
        pytest.skip(f"{package} has no {'command' if commands else 'library'} modules yet")
    forbidden = FORBIDDEN[package] - ({"matplotlib"} if commands else set())  # commands may plot
    hit = _loaded_after_import(modules) & forbidden
    assert not hit, f"{package} ({'commands' if commands else 'library'}) loads {sorted(hit)}"


def test_dispatcher_does_not_load_groups_eagerly():
    loaded = _loaded_after_import(["ibso.main"])
    assert not loaded & {"pybullet", "matplotlib", "sim"}
