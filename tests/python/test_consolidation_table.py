"""The consolidation acceptance table of docs/accuracy.md is rebuilt from its
committed data, studies/consolidation/acceptance.jsonl, by the command the
doc names: every row it prints is in the doc, and the doc has no other."""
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
    rows = [line for line in table.splitlines()[2:]]
    doc = (ROOT / "docs" / "accuracy.md").read_text().splitlines()
    documented = [line.strip() for line in doc if line.strip().startswith("| `{")]
    assert rows, "no rows in the committed data"
    assert documented == rows
