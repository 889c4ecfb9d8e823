"""The documents hold: every relative link of every Markdown file resolves,
no file cites the model document outside the repository, and the parameter
tables of README.md and docs/model.md give the FMU's defaults at the
precision the FMU uses them (the committed modelDescription.xml)."""

import re
import subprocess
import xml.etree.ElementTree as ET

from conftest import ROOT

LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
PARAMETERS = ["m1", "r1", "I1", "L1", "m2", "r2", "I2", "L2", "g", "beta1"]


def tracked(*patterns):
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True, text=True, check=True)
    return [ROOT / line for line in out.stdout.splitlines()]


def test_every_relative_link_of_every_markdown_file_resolves():
    documents = tracked("*.md")
    assert len(documents) >= 10
    broken = []
    for doc in documents:
        text = re.sub(r"```.*?```", "", doc.read_text(), flags=re.S)
        for target in LINK.findall(text):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            path = target.split("#")[0]
            if not (doc.parent / path).exists():
                broken.append(f"{doc.relative_to(ROOT)}: {target}")
    assert not broken, broken


def test_no_file_cites_a_model_document_outside_the_repository():
    assert (ROOT / "docs/model.md").exists()
    out = subprocess.run(["git", "grep", "-n", "-I", r"\bMODEL\.md", "--", ":!tests/python/test_documents.py"],
                         cwd=ROOT, capture_output=True, text=True)
    assert out.stdout == "", out.stdout


def start_values():
    tree = ET.parse(ROOT / "modelDescription/modelDescription.xml")
    return {v.get("name"): float(v.find("Real").get("start")) for v in tree.iter("ScalarVariable")
            if v.get("name") in PARAMETERS + ["beta2"]}


def test_the_readme_parameter_table_gives_the_fmu_defaults_exactly():
    starts = start_values()
    rows = {}
    for line in (ROOT / "README.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 5 and cells[1] in ("parameter", "input"):
            names = re.findall(r"`(\w+)`", cells[0])
            values = [v.strip() for v in cells[3].split(",")] if cells[3] else []
            if len(names) == len(values):
                rows.update(zip(names, values))
    for name in PARAMETERS + ["beta2"]:
        assert name in rows, name
        # As written, the number is the start value (no rounding).
        assert float(rows[name]) == starts[name], (name, rows[name], starts[name])


def test_the_model_document_gives_every_parameter_as_the_fmu_uses_it():
    starts = start_values()
    table = {}
    for line in (ROOT / "docs/model.md").read_text().splitlines():
        m = re.match(r"\| (\w+)(?: \([^|]*\))? \| ([-0-9.]+) \|", line)
        if m:
            table[m.group(1).replace("β", "beta")] = m.group(2)
    for line in (ROOT / "docs/model.md").read_text().splitlines():
        m = re.match(r"\| β([12]) \| ([-0-9.]+) \|", line)
        if m:
            table[f"beta{m.group(1)}"] = m.group(2)
    for name in PARAMETERS + ["beta2"]:
        assert name in table, (name, sorted(table))
        assert float(table[name]) == starts[name], (name, table[name], starts[name])
