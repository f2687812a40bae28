"""The house: a generic core that imports neither the builder nor the studies and names no part
of the AUH; the builder imports the core's errors only; the top-level package loads lazily."""
import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "orchestrator"
# words that only the AUH studies may use (the vehicle, its guidance and their signals)
AUH_WORDS = re.compile(r"\b(guidance|autopilot|vehicle|x_e|y_e|tau_N|psi_d|circle|AUH|IELOS)\b",
                       re.IGNORECASE)


def loaded_modules(statement: str) -> set[str]:
    """The orchestrator modules a fresh interpreter has loaded after `statement`."""
    code = f"import sys; {statement}; print(sorted(m for m in sys.modules " \
           f"if m.split('.')[0] == 'orchestrator'))"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    return set(ast.literal_eval(run.stdout.strip()))


def core_modules() -> list[str]:
    return sorted(f"orchestrator.core.{p.stem}" for p in (PACKAGE / "core").glob("*.py")
                  if p.stem != "__init__")


def test_the_core_alone_loads_nothing_of_the_builder_the_studies_or_the_api():
    loaded = loaded_modules("; ".join(f"import {m}" for m in core_modules()))
    assert set(core_modules()) <= loaded
    outside = {m for m in loaded if m not in ("orchestrator", "orchestrator.core")
               and not m.startswith("orchestrator.core.")}
    assert outside == set(), outside


def test_the_builder_loads_only_the_core_errors_besides_itself():
    loaded = loaded_modules("import orchestrator.builder.build")
    assert {m for m in loaded if m.startswith("orchestrator.core.")} == {
        "orchestrator.core.errors"}
    assert not any(m.startswith(("orchestrator.studies", "orchestrator.api")) for m in loaded)


@pytest.mark.parametrize("path", sorted((PACKAGE / "core").glob("*.py")), ids=lambda p: p.name)
def test_no_core_module_names_the_auh(path):
    found = [(number, line.strip()) for number, line in
             enumerate(path.read_text().splitlines(), start=1) if AUH_WORDS.search(line)]
    assert found == [], f"{path.name}: {found}"


def imported_modules(path: Path) -> list[str]:
    """The absolute names of the orchestrator modules a file imports (relative ones resolved)."""
    package = list(path.relative_to(PACKAGE.parent).with_suffix("").parts[:-1])
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            names += [module] if node.module else [f"{module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names += [a.name for a in node.names]
    return [n for n in names if n.split(".")[0] == "orchestrator"]


def test_imports_go_one_way_core_builder_studies():
    """No module of a part imports a higher part, nor the API or the command line."""
    rank = {"core": 0, "builder": 1, "studies": 2, "api": 3, "cli": 3}
    offenders = []
    for part in ("core", "builder", "studies"):
        for path in (PACKAGE / part).rglob("*.py"):
            for name in imported_modules(path):
                target = name.split(".")[1] if "." in name else "api"   # bare package: its API
                if rank.get(target, 0) > rank[part]:
                    offenders.append(f"{path.relative_to(PACKAGE)} imports {name}")
    assert offenders == []


def _table_loops(tree):
    """(loop target, loop body nodes) of every loop or comprehension over an interface table
    (a name or attribute VARIABLES or variables), or over `enumerate` or `map` of one."""
    def over_table(node) -> bool:
        if isinstance(node, ast.Call) and getattr(node.func, "id", "") in ("enumerate", "map"):
            return any(over_table(arg) for arg in node.args)
        return (getattr(node, "id", None) or getattr(node, "attr", None)) in ("VARIABLES",
                                                                            "variables")
    for node in ast.walk(tree):
        if isinstance(node, ast.For) and over_table(node.iter):
            yield node.target, node.body
        elif isinstance(node, (ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp)):
            for generator in node.generators:
                if over_table(generator.iter):
                    yield generator.target, [node]


def test_interface_rows_are_read_by_field_name_everywhere():
    """The interface tables' rows are named records: no loop unpacks a row into its nine
    fields, and no row is indexed by position (row[0], row[2]...)."""
    root = PACKAGE.parent
    offenders = []
    for path in [*(root / "fmus").rglob("*.py"), *PACKAGE.rglob("*.py"),
                 *(root / "tests").rglob("*.py")]:
        tree = ast.parse(path.read_text())
        for target, body in _table_loops(tree):
            rows = {n.id for n in ast.walk(target) if isinstance(n, ast.Name)}
            if isinstance(target, ast.Tuple) and len(target.elts) > 2:
                offenders.append(f"{path.relative_to(root)}:{target.lineno}: unpacks a row")
            for node in (n for part in body for n in ast.walk(part)):
                if isinstance(node, ast.Subscript) and getattr(node.value, "id", None) in rows \
                        and isinstance(node.slice, ast.Constant) \
                        and isinstance(node.slice.value, int):
                    offenders.append(f"{path.relative_to(root)}:{node.lineno}: indexes a row")
    assert offenders == []
