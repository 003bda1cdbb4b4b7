"""docs/architecture.md and the built FMUs describe the same interface."""
import re
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from cosim.build import ensure_fmu, fmu_scripts

ROOT = Path(__file__).resolve().parent.parent
TYPES = {"R": "Real", "I": "Integer"}


def expand(cell):
    """Variable names of a table cell: `a`, `b`; `x[1]`..`x[3]`; `wheel[i].Fx` (i = 1..3)."""
    names = []
    for first, last, single in re.findall(r"`([^`]+)`\.\.`([^`]+)`|`([^`]+)`", cell):
        if single:
            names.extend(single.replace("[i]", f"[{i}]") for i in (1, 2, 3)) \
                if "[i]" in single else names.append(single)
        else:
            lo = int(re.search(r"\[(\d+)\]", first).group(1))
            hi = int(re.search(r"\[(\d+)\]", last).group(1))
            names.extend(re.sub(r"\[\d+\]", f"[{i}]", first, count=1) for i in range(lo, hi + 1))
    return names


def contract_tables():
    """{model: {name: (type, causality, unit)}} from docs/architecture.md."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    tables = {}
    for model, body in re.findall(r"^### (\w+)\n(.*?)(?=^### |\Z)", text, re.S | re.M):
        rows = {}
        for line in body.splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) == 5 and cells[1] in TYPES:
                for name in expand(cells[0]):
                    rows[name] = (TYPES[cells[1]], cells[2], cells[3] or None)
        if rows:
            tables[model] = rows
    return tables


def readme_parameters(model):
    """Names in backticks in the first column of the tables of the FMU's readme."""
    readme = fmu_scripts()[model].parent / "readme.md"
    names = set()
    for line in readme.read_text().splitlines():
        if line.startswith("|"):
            names.update(expand(line.strip().strip("|").split("|")[0]))
    return names


def fmu_variables(model):
    with zipfile.ZipFile(ensure_fmu(model)) as z:
        md = etree.fromstring(z.read("modelDescription.xml"))
    out = {}
    for var in md.find("ModelVariables"):
        typed = var[0]
        out[var.get("name")] = (typed.tag, var.get("causality"), typed.get("unit"))
    return out


def test_expand_forms():
    assert expand("`x[1]`, `x[2]`") == ["x[1]", "x[2]"]
    assert expand("`height[1]`..`height[3]`") == ["height[1]", "height[2]", "height[3]"]
    assert expand("`wheel[i].Fx`") == ["wheel[1].Fx", "wheel[2].Fx", "wheel[3].Fx"]


def test_every_fmu_has_a_contract_table():
    assert set(contract_tables()) == set(fmu_scripts())


@pytest.mark.parametrize("model", sorted(fmu_scripts()))
def test_fmu_matches_contract(model):
    contract = contract_tables()[model]
    actual = fmu_variables(model)
    for name, expected in contract.items():
        assert name in actual, f"{model}: contract variable {name} missing from the FMU"
        unit = actual[name][2]
        assert actual[name][:2] == expected[:2], f"{model}.{name}: {actual[name]} != {expected}"
        if expected[0] == "Real":
            assert unit == (expected[2] or "1"), f"{model}.{name}: unit {unit} != {expected[2]}"
    documented = readme_parameters(model)
    for name, (_, causality, _) in actual.items():
        if name not in contract:
            assert causality == "parameter", \
                f"{model}: {causality} {name} is not in docs/architecture.md"
            assert name in documented, \
                f"{model}: parameter {name} is in neither the contract nor the FMU readme"


def contract_connections():
    text = (ROOT / "docs" / "architecture.md").read_text()
    section = text.split("### Connections")[1].split("###")[0]
    links = set()
    for src, dst in re.findall(r"^\| `([^`]+)` \| `([^`]+)` \|$", section, re.M):
        for i in (1, 2, 3):
            if "<i+1>" in dst and i == 3:
                continue  # along the track: each wheel to the one behind it
            a = src.replace("<i>", str(i)).replace("[i]", f"[{i}]")
            b = dst.replace("<i+1>", str(i + 1)).replace("<i>", str(i)).replace("[i]", f"[{i}]")
            links.add(tuple(a.split(".", 1)) + tuple(b.split(".", 1)))
    return links


def test_master_connections_equal_the_contract():
    from cosim.master import connections
    assert set(connections()) == contract_connections()
    assert len(connections()) == 3 * 40 + 2 * 3
