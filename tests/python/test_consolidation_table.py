"""The consolidation acceptance tables of docs/accuracy.md are rebuilt from
their committed data, studies/consolidation/acceptance.jsonl, by the command
the doc names: every form row it prints is in the doc, and the doc has no
other; the packings' table follows."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def load_acceptance():
    spec = importlib.util.spec_from_file_location("consolidation_acceptance",
                                                  ROOT / "bench" / "consolidation_acceptance.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_consolidation_table_is_rebuilt_from_its_committed_data():
    table = load_acceptance().table(ROOT / "studies" / "consolidation" / "acceptance.jsonl")
    lines = table.splitlines()
    rows = [line for line in lines if line.startswith("| `{")]
    packings = [line for line in lines if line[:2] == "| " and line[2:3].isdigit()]
    doc = [line.strip() for line in (ROOT / "docs" / "accuracy.md").read_text().splitlines()]
    documented = [line for line in doc if line.startswith("| `{")]
    assert rows and packings, "no rows in the committed data"
    assert documented == rows
    # The packings' moduli and rattlers, as the same command prints them.
    start = doc.index("| packing | M drained [E] | M from the swelling [E] | rattlers' share of the solid |")
    assert doc[start + 2:start + 2 + len(packings)] == packings
