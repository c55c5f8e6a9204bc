"""The layering of docs/design.md, read from the source: the core never imports bpy, no module
imports a higher layer, and no modules import each other in a circle."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = "affine_bake"
CORE = ("aa_core", "shader_nodes", "bake", "lightfield")
BLENDER_MODULES = {"bpy", "bmesh", "mathutils", "bpy_extras", "gpu", "bl_pkg"}
# Lower numbers are lower layers; a module may import its own layer and those below.
LAYER = {"aa_core": 0, "shader_nodes": 1, "bake": 2, "lightfield": 2, "blender": 3, "api": 3,
         "jobs": 4, "cli": 5, "operators": 5, "panels": 5, "__init__": 6, "__main__": 6}
NOT_SIDEWAYS = {("bake", "lightfield"), ("lightfield", "bake")}


def _package_files() -> list[Path]:
    shipped = [p for p in ROOT.rglob("*.py") if not p.relative_to(ROOT).parts[0].startswith(
        (".", "tests", "bench", "matrix", "build", "dist", "wheels", "demo_out"))]
    return sorted(shipped)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join([PACKAGE, *parts]) if parts != ["__init__"] else PACKAGE


MODULES = {_module_name(p): p for p in _package_files()}


def _imports(path: Path) -> list[tuple[str, int]]:
    """Every module `path` imports (at any depth of the file), resolved to absolute names."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                full = f"{base}.{alias.name}"
                found.append((full if full in MODULES else base, node.lineno))
    return found


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_package_folder_has_a_layer():
    assert {_layer(m) for m in MODULES} <= set(LAYER)


def test_the_core_never_imports_blender():
    offenders = [f"{MODULES[m].relative_to(ROOT)}:{line} imports {imp}"
                 for m in MODULES if _layer(m) in CORE and m != f"{PACKAGE}.shader_nodes.translate"
                 for imp, line in _imports(MODULES[m]) if imp.split(".")[0] in BLENDER_MODULES]
    assert offenders == []


def test_no_module_imports_a_higher_layer():
    offenders = []
    for m, path in MODULES.items():
        for imp, line in _imports(path):
            if not imp.startswith(PACKAGE + ".") or imp == PACKAGE:
                continue
            mine, theirs = _layer(m), _layer(imp)
            if LAYER[theirs] > LAYER[mine] or (mine, theirs) in NOT_SIDEWAYS:
                offenders.append(f"{path.relative_to(ROOT)}:{line} ({mine}) imports {imp}")
    assert offenders == []


def test_no_import_circle():
    graph = {m: {imp for imp, _ in _imports(p) if imp in MODULES and imp != m}
             for m, p in MODULES.items()}
    for m in MODULES:  # a package's __init__ runs before its submodules: not an edge back
        graph[m] = {d for d in graph[m] if not m.startswith(d + ".")}
    assert _cycles(graph) == []


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.remove(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_core_imports_and_runs_where_bpy_cannot_be_imported():
    """Importing every core module with bpy made unimportable, then sampling a plain graph."""
    core = sorted(m for m in MODULES if _layer(m) in CORE
                  and m != f"{PACKAGE}.shader_nodes.translate")
    script = (
        "import sys\n"
        "for name in ('bpy', 'bmesh', 'mathutils'): sys.modules[name] = None\n"
        "import importlib\n"
        f"for m in {core!r}: importlib.import_module(m)\n"
        "import numpy as np\n"
        "from affine_bake.bake.synthetic import FunctionSampler\n"
        "from affine_bake.bake import bake_texture\n"
        "r = bake_texture(FunctionSampler(lambda ar, u, v: [u * v], 1), resolution=8,\n"
        "                 tolerance=1 / 64, method='aa')\n"
        "assert float(np.nanmax(r.error)) <= 1 / 64, r.error\n"
        "print('ok')\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "ok"
