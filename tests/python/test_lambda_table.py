"""docs/results.md's "λ: what sets it" is its committed archives: the command
the doc names (`gouge lambda-study` on the study archives) prints the doc's
five tables line for line, and the derived files kept beside the doc are the
ones it writes."""
import csv
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "results.md"
ANCHOR = "### λ: what sets it"
ARCHIVES = ["studies/dry-600-seeds.jsonl.gz", "studies/lambda-hold-dry.jsonl.gz",
            "studies/lambda-sigma-dry.jsonl.gz", "studies/lambda-damping-dry.jsonl.gz",
            "studies/wet-600-default-form-rerun.jsonl.gz", "studies/lambda-sigma-wet.jsonl.gz",
            "studies/wet-600-kc-default-form.jsonl.gz"]
KEPT = ROOT / "docs" / "figures" / "sweeps" / "lambda"


def doc_tables() -> list:
    lines = DOC.read_text().splitlines()
    start = lines.index(ANCHOR)
    end = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("#"))
    return [line for line in lines[start:end] if line.startswith("|")]


def test_the_lambda_tables_are_their_archives(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gouge", "lambda-study", *[str(ROOT / a) for a in ARCHIVES],
                        "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    printed = [line for line in r.stdout.splitlines() if line.startswith("|")]
    assert len(printed) >= 8 and doc_tables() == printed
    for name in ("lambda_cases.csv", "lambda_summary.csv", "lambda_pooled.csv"):
        assert list(csv.reader(open(KEPT / name))) == list(csv.reader(open(tmp_path / name))), name
