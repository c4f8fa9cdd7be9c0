"""The package's layers: which modules of ``post/`` may import which (pure Python, nothing imported).

Every module of ``post/`` (its ``*.py`` files; ``post/schemas/`` holds the tables' schemas, no code)
is assigned one of three layers, and its imports of other ``post`` modules, at module level and
inside functions alike (read with `ast`), may only reach its own layer or one below:

- core primitives: tables and their loading, atomic writes, dumps, figures' backend, the command
  lines' refusal, the LIGGGHTS runner and the decks it runs (heap, bead drop, funnel, materials),
  the replicate statistics;
- study analyses: functions on particles, images and numbers that compute a study's result;
- workflow steps: the command lines the rules run (``*_study``, the diagnosis's jobs, the bank,
  the size series, captions, animations), which may import anything below.

See docs/workflow.md, "The package's layers".
"""

import ast
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
POST = ROOT / "post"

CORE, ANALYSIS, WORKFLOW = 0, 1, 2
LAYER_NAMES = {CORE: "core", ANALYSIS: "analysis", WORKFLOW: "workflow"}

LAYERS = {
    # core primitives
    "__init__": CORE,
    "cli": CORE,
    "config": CORE,
    "dumps": CORE,
    "funnel": CORE,
    "heap": CORE,           # a heap deck's context, its run and the checks of its outcome
    "io": CORE,
    "liggghts": CORE,
    "materials": CORE,
    "plotting": CORE,
    "restitution": CORE,    # the drop deck and its run, and Eq. (1)-(2): the tables' checks use them
    "stats": CORE,
    "tables": CORE,
    # study analyses
    "calibration": ANALYSIS,
    "diagnosis": ANALYSIS,  # the diagnosis's statistics
    "dip": ANALYSIS,
    "extensions": ANALYSIS,
    "finite_size": ANALYSIS,
    "measured": ANALYSIS,
    "parametric": ANALYSIS,
    "render": ANALYSIS,
    "repose": ANALYSIS,
    "segregation": ANALYSIS,
    "segregation_geometry": ANALYSIS,
    # workflow steps
    "animate": WORKFLOW,
    "bank": WORKFLOW,
    "captions": WORKFLOW,
    "diagnosis_pair": WORKFLOW,
    "diagnosis_plan": WORKFLOW,
    "diagnosis_power": WORKFLOW,
    "diagnosis_next": WORKFLOW,
    "diagnosis_report": WORKFLOW,
    "diagnosis_runs": WORKFLOW,
    "diagnosis_study": WORKFLOW,
    "equivalence_study": WORKFLOW,
    "parametric_study": WORKFLOW,
    "power_emulator": WORKFLOW,
    "repose_study": WORKFLOW,
    "restitution_study": WORKFLOW,
    "segregation_study": WORKFLOW,
    "size_series": WORKFLOW,
}

#: (importer, imported) pairs allowed to reach a higher layer, each with why. Kept to a minimum: a
#: helper in the wrong layer is moved, not excepted. None at present.
KNOWN_EXCEPTIONS: dict[tuple[str, str], str] = {}


def modules() -> list[str]:
    return sorted(p.stem for p in POST.glob("*.py"))


def post_imports(tree: ast.AST, known: set[str], module_level_only: bool = False) -> set[str]:
    """The ``post`` modules an AST imports (``import post.x``, ``from post import x``, ``from post.x
    import ...``, relative forms too); ``module_level_only``: none inside a function's body."""
    found = set()

    def visit(node):
        if module_level_only and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "post" and len(parts) > 1:
                    found.add(parts[1])
        elif isinstance(node, ast.ImportFrom):
            parts = (node.module or "").split(".") if node.module else []
            if node.level == 0 and parts[:1] == ["post"]:
                parts = parts[1:]
            elif node.level != 1:
                parts = None   # another package
            if parts is not None:
                if parts:
                    found.add(parts[0])
                else:   # from post import x, y
                    found.update(alias.name for alias in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found & known


@cache
def import_graph(module_level_only: bool = False) -> dict[str, set[str]]:
    known = set(modules())
    return {m: post_imports(ast.parse((POST / f"{m}.py").read_text()), known, module_level_only) - {m}
            for m in known}


def test_every_module_is_assigned_a_layer():
    unassigned = [m for m in modules() if m not in LAYERS]
    assert not unassigned, (f"post/{unassigned[0]}.py has no layer: assign it one in LAYERS of "
                            f"tests/test_layers.py (core, analysis or workflow; docs/workflow.md, "
                            f"\"The package's layers\"), all unassigned: {unassigned}")
    gone = sorted(set(LAYERS) - set(modules()))
    assert not gone, f"LAYERS names modules that no longer exist: {gone}"


@pytest.mark.parametrize("module", modules())
def test_a_module_imports_nothing_above_its_layer(module):
    layer = LAYERS.get(module)
    if layer is None:
        pytest.skip("unassigned (test_every_module_is_assigned_a_layer fails)")
    above = sorted(m for m in import_graph()[module]
                   if LAYERS.get(m, WORKFLOW) > layer and (module, m) not in KNOWN_EXCEPTIONS)
    assert not above, (f"post/{module}.py ({LAYER_NAMES[layer]}) imports "
                       + ", ".join(f"{m} ({LAYER_NAMES[LAYERS.get(m, WORKFLOW)]})" for m in above)
                       + ": move the helper it needs down a layer")


def test_every_known_exception_is_still_an_import():
    graph = import_graph()
    stale = [pair for pair in KNOWN_EXCEPTIONS if pair[1] not in graph.get(pair[0], set())]
    assert not stale, f"known exceptions no module needs any more (remove them): {stale}"


def test_the_module_level_imports_have_no_cycle():
    # a cycle at module level makes an import order-dependent; one module's import inside a
    # function (post.bank of post.diagnosis_runs, the diagnosis's plan and power of
    # post.diagnosis_study) breaks it
    graph = import_graph(module_level_only=True)
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m):
        state[m] = 1
        path.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycle = path[path.index(n):] + [n]
                pytest.fail("module-level import cycle: " + " -> ".join(cycle))
            if n not in state:
                visit(n)
        path.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_the_import_reader_sees_every_form():
    tree = ast.parse("import post.heap\nimport post.io as pio\nfrom post import cli, tables as t\n"
                     "from post.repose import read_dump\nfrom . import stats\nimport numpy\nfrom scipy import stats\n"
                     "def f():\n    from post import bank\n")
    known = {"heap", "io", "cli", "tables", "repose", "stats", "bank"}
    assert post_imports(tree, known) == known
    assert post_imports(tree, known, module_level_only=True) == known - {"bank"}
