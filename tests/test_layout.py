"""The layout of cosim/ by job (issue 25): no import circle between its modules, the
command line's run (cosim/run.py, cosim/runs.py) without the sweeps, the plots' process
importing nothing of ours but the PNG names, and every documented command found by its
name."""
import ast
import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COSIM = ROOT / "cosim"


def module_name(path):
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports():
    """{module: set of the cosim modules it imports, anywhere in it}."""
    modules = {module_name(p): p for p in COSIM.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add(node.module)
                found |= {f"{node.module}.{a.name}" for a in node.names}
        graph[name] = {m for m in found if m in modules and m != name}
    return graph


def reachable(graph, start):
    seen, todo = set(), [start]
    while todo:
        for m in graph[todo.pop()]:
            if m not in seen:
                seen.add(m)
                todo.append(m)
    return seen


def test_no_module_of_cosim_imports_itself_round_a_circle():
    graph = imports()
    circles = sorted(m for m in graph if m in reachable(graph, m)
                     and m not in ("cosim",))   # the package itself (its submodules' parent)
    assert circles == []


def test_the_command_lines_run_does_not_import_the_sweeps():
    graph = imports()
    for module in ("cosim.run", "cosim.runs"):
        assert not {m for m in reachable(graph, module) if m.startswith("cosim.experiment")}


def test_the_plots_process_imports_nothing_of_ours_but_the_png_names():
    graph = imports()
    assert graph["cosim.outputs.plot_process"] - {"cosim.outputs.run_plots"} == {"cosim.outputs"}
    assert graph["cosim.outputs"] == set()


def test_every_documented_command_is_found_by_its_name():
    text = (ROOT / "README.md").read_text()
    names = set(re.findall(r"python -m (cosim(?:\.\w+)+)", text))
    assert {"cosim.paper_cases", "cosim.single_wheel", "cosim.validation", "cosim.crosscheck",
            "cosim.experiment", "cosim.ssp", "cosim.build"} <= names
    assert sorted(n for n in names if importlib.util.find_spec(n) is None) == []
