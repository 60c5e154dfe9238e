"""The package's layers import only downwards (README, "How the code is organised").

Every module of ``src/momaslope`` is parsed (not imported) and each of its ``momaslope`` imports, at module
level or inside functions, is checked against the layer order below. A new module in an unknown folder
fails the test until it is given a layer.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "momaslope"

#: Lowest first; a module may import its own layer and those before it.
LAYERS = ["_jit", "errors", "_validation", "reference", "robot", "model", "mujoco", "control", "sim", "analysis", "runs",
          "viz", "cli"]


def layer_of(parts: tuple[str, ...]) -> str:
    head = parts[0].removesuffix(".py")
    return head


def imported_modules(source: str, relative: tuple[str, ...]) -> list[tuple[int, tuple[str, ...]]]:
    """(line, module path inside momaslope) of every momaslope import in ``source``, the text of the module
    at ``relative`` (its path parts inside the package, without ``.py``)."""
    package = relative[:-1]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)]
                target = base + tuple(node.module.split(".")) if node.module else base + (node.names[0].name,)
            elif node.module and node.module.split(".")[0] == "momaslope":
                target = tuple(node.module.split(".")[1:])
            else:
                continue
            found.append((node.lineno, target))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "momaslope":
                    found.append((node.lineno, tuple(alias.name.split(".")[1:])))
    return found


MODULES = sorted(path for path in PACKAGE.rglob("*.py") if path.relative_to(PACKAGE).parts[0] != "__init__.py")


@pytest.mark.parametrize("path", MODULES, ids=lambda path: str(path.relative_to(PACKAGE)))
def test_module_imports_only_its_layer_and_below(path):
    own = layer_of(path.relative_to(PACKAGE).parts)
    assert own in LAYERS, f"{path.relative_to(PACKAGE)}: folder '{own}' has no layer in LAYERS"
    relative = path.relative_to(PACKAGE).with_suffix("").parts
    for line, target in imported_modules(path.read_text(), relative):
        if not target:
            continue
        other = layer_of(target)
        assert other in LAYERS, f"{path.name}:{line} imports unknown top-level module {'.'.join(target)}"
        assert LAYERS.index(other) <= LAYERS.index(own), (
            f"{path.relative_to(PACKAGE)}:{line} ({own}) imports {'.'.join(target)} ({other}), a higher layer")


def test_the_checker_sees_an_upward_import():
    """An upward import written as a model module would write it is found and ranked higher (the test can fail)."""
    found = imported_modules("import numpy\nfrom ..sim.run import run_scenario\nfrom .kinematics import rot_y\n",
                             ("model", "probe"))
    assert found == [(2, ("sim", "run")), (3, ("model", "kinematics"))]
    assert LAYERS.index(layer_of(found[0][1])) > LAYERS.index("model")
    assert imported_modules("from . import runs\n", ("cli", "__init__")) == [(1, ("cli", "runs"))]
