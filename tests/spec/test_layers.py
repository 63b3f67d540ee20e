"""The house's shape: arrows point down, no circles, the spec layer imports nothing of torch."""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2] / "asvrl"

#: lowest first; a unit (a subpackage or a top-level module of asvrl) imports only units of lower
#: layers. ``testing`` holds fixtures above everything; no production unit imports it.
LAYERS = (
    {"asvrl", "_lazy", "spec", "geometry"},
    {"checkpoint", "nn"},
    {"envs", "perception"},
    {"transforms", "integration", "baselines", "sysid"},
    {"evaluation", "training", "gym_envs", "deploy", "logs"},
    {"sweep"},
    {"cli"},
    {"__main__"},
    {"testing"},
)


def _modules():
    for f in sorted(ROOT.rglob("*.py")):
        parts = f.relative_to(ROOT.parent).with_suffix("").parts
        yield (".".join(parts[:-1]) if parts[-1] == "__init__" else ".".join(parts)), f


def _imports(tree, top_level_only: bool):
    nodes = tree.body if top_level_only else ast.walk(tree)
    for n in nodes:
        if isinstance(n, ast.ImportFrom) and n.module and n.level == 0 and n.module.startswith("asvrl"):
            yield n.module
            for a in n.names:  # "from asvrl.x import y" may import the module asvrl.x.y
                yield f"{n.module}.{a.name}"
        elif isinstance(n, ast.Import):
            yield from (a.name for a in n.names if a.name.startswith("asvrl"))


def _unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "asvrl"


def test_every_import_points_to_a_lower_layer():
    rank = {u: i for i, layer in enumerate(LAYERS) for u in layer}
    wrong = []
    for mod, f in _modules():
        src = _unit(mod)
        assert src in rank, f"{mod}: unit {src!r} has no layer in this test"
        for target in _imports(ast.parse(f.read_text()), top_level_only=False):
            dst = _unit(target)
            if dst != src and dst in rank and rank[dst] >= rank[src]:
                wrong.append(f"{mod} -> {target}")
    assert not wrong, "imports up or sideways:\n" + "\n".join(sorted(set(wrong)))


def test_no_module_import_cycle():
    names = dict(_modules())
    graph = {m: {t for t in _imports(ast.parse(f.read_text()), top_level_only=True) if t in names and t != m}
             for m, f in names.items()}  # fmt: skip
    # a package's __init__ re-exporting its modules is not a cycle with a module importing a sibling
    state, cycle = {}, []

    def visit(m, path):
        state[m] = 1
        for t in graph[m]:
            if m.startswith(t + ".") or t.startswith(m + "."):
                continue  # parent package <-> its own module
            if state.get(t) == 1:
                cycle.append(path[path.index(t):] + [t] if t in path else [m, t])
            elif t not in state:
                visit(t, path + [t])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])
    assert not cycle, f"import cycles: {cycle[:3]}"


def test_the_spec_layer_imports_nothing_of_torch():
    code = ("import sys, asvrl.spec, asvrl.geometry; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'torch', 'torchrl', 'tensordict', 'scipy'}))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_modules_and_functions_stay_readable():
    recipes = ROOT.parent / "recipes"
    long_files = [f"{f.name}: {n}" for _, f in _modules() if (n := len(f.read_text().splitlines())) > 450]
    assert not long_files, f"files over 450 lines: {long_files}"
    long_functions = []
    for f in [f for _, f in _modules()] + sorted(recipes.glob("*.py")):
        for n in ast.walk(ast.parse(f.read_text())):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.end_lineno - n.lineno + 1 > 80:
                long_functions.append(f"{f.name}:{n.lineno} {n.name}")
    assert not long_functions, f"functions over 80 lines: {long_functions}"


def test_angles_are_wrapped_in_one_place():
    import re

    inline = re.compile(r"atan2\(\s*(?:math\.|np\.|torch\.)?sin\(")
    recipes = ROOT.parent / "recipes"
    found = [f"{f}" for f in [f for m, f in _modules() if not m.startswith("asvrl.geometry")] + sorted(recipes.glob("*.py"))
             if inline.search(f.read_text())]  # fmt: skip
    assert not found, f"inline angle wraps (use asvrl.geometry.wrap_angle): {found}"
