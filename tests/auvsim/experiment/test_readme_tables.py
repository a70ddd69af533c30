"""The README's result tables are the committed reproduction's paper.json, generated
(scripts/readme_tables.py), never copied by hand (issue 23, item 3)."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "scripts"))
import readme_tables  # noqa: E402

README = ROOT / "README.md"
PAPER_JSON = ROOT / "docs" / "results" / "paper" / "paper.json"


def report():
    return json.loads(PAPER_JSON.read_text(encoding="utf-8"))


def test_readme_tables_are_paper_json():
    blocks = readme_tables.render(report())
    text = README.read_text(encoding="utf-8")
    _, changed = readme_tables.update(text, blocks)
    assert changed == [], (
        f"README blocks {changed} disagree with {PAPER_JSON.relative_to(ROOT)}: "
        "run python scripts/readme_tables.py"
    )
    assert readme_tables.main(["--check"]) == 0


def test_a_number_edited_by_hand_is_caught(tmp_path):
    # Change one digit of the Table 2 block (the FCP executed time's first digit).
    text = README.read_text(encoding="utf-8")
    block = re.search(r"<!-- paper\.json:table2 -->\n(.*?)<!-- /paper\.json:table2 -->", text, re.S)
    line = next(ln for ln in block.group(1).splitlines() if ln.startswith("| executed time (s) |"))
    edited = re.sub(
        r"(\d)(\.\d)", lambda m: f"{(int(m.group(1)) + 1) % 10}{m.group(2)}", line, count=1
    )
    assert edited != line
    readme = tmp_path / "README.md"
    readme.write_text(text.replace(line, edited, 1), encoding="utf-8")
    assert readme_tables.main(["--check", "--readme", str(readme)]) == 1
    assert readme_tables.main(["--readme", str(readme)]) == 0  # regenerating repairs it
    assert readme.read_text(encoding="utf-8") == text


def test_blocks_hold_the_json_numbers_by_hand():
    r = report()
    blocks = readme_tables.render(r)
    table2 = next(e for e in r["experiments"] if e["experiment"] == "table2")
    fcp = next(
        m
        for m in table2["summary"]["means"]
        if (m["metric"], m["arm"]) == ("execution_time_s", "fcp")
    )
    row = next(ln for ln in blocks["table2"].splitlines() if ln.startswith("| executed time (s) |"))
    assert row.split(" | ")[3].startswith(f"{fcp['mean']:.1f}")
    energy = next(e for e in table2["summary"]["energy"] if e["reference"] == "scp")
    fcp_scp = next(ln for ln in blocks["table2"].splitlines() if ln.startswith("| FCP vs SCP |"))
    assert f"{energy['energy_saving_pct']:.1f}" in fcp_scp
    assert r["provenance"]["commit"][:10] in blocks["provenance"]
    # Fig. 10's SEP at 2 m is in the verdicts, on one side or the other.
    assert "safety rate % at 2 m, sep" in blocks["verdicts"]


def test_missing_markers_are_one_line_and_exit_2(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n", encoding="utf-8")
    assert readme_tables.main(["--check", "--readme", str(readme)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no markers for block(s)" in err


@pytest.mark.parametrize("name", sorted(readme_tables.BLOCKS))
def test_every_block_has_its_markers_in_the_readme(name):
    text = README.read_text(encoding="utf-8")
    assert f"<!-- paper.json:{name} -->" in text and f"<!-- /paper.json:{name} -->" in text
