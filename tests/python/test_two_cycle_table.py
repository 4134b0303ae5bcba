"""docs/results.md's table "The delay in the second cycle" is rebuilt from
its committed archive by the command the doc names (`gouge study tables
studies/wet-600-two-cycles.jsonl.gz --out DIR`): each seed's delays and
mu_static as the doc shows them, and the means ± standard errors of the
table's last column from the rebuilt summary.csv, to the digits shown."""
import csv
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "results.md"


def doc_rows():
    lines = DOC.read_text().splitlines()
    start = lines.index("### The delay in the second cycle")
    head = next(i for i in range(start, len(lines)) if lines[i].startswith("| seed |"))
    end = next(i for i in range(head, len(lines)) if not lines[i].startswith("|"))
    return {cells[0]: cells[1:] for cells in
            ([c.strip().strip("*") for c in line.strip().strip("|").split("|")] for line in lines[head + 2:end])}


def test_two_cycle_table_is_its_archive(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gouge", "study", "tables", str(ROOT / "studies/wet-600-two-cycles.jsonl.gz"),
                        "--out", str(tmp_path), "--no-figures"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    cases = sorted(csv.DictReader(open(tmp_path / "cases.csv")), key=lambda c: int(c["seed"]))
    summary = {row["quantity"]: row for row in csv.DictReader(open(tmp_path / "summary.csv"))}
    rows = doc_rows()
    assert len(cases) == 8 and [int(c["seed"]) for c in cases] == list(range(1, 9))
    first, second = rows["first cycle's delay [t0]"], rows["second cycle's delay [t0]"]
    for k, case in enumerate(cases):
        assert round(float(case["failure_delay_t0"])) == int(first[k]), (k, case["failure_delay_t0"])
        assert round(float(case["failure_delay_t0_c1"])) == int(second[k]), (k, case["failure_delay_t0_c1"])
        mu = rows["mu_static, first / second"][k].split(" / ")
        assert f"{float(case['mu_static']):.3f}" == mu[0] and f"{float(case['mu_static_c1']):.3f}" == mu[1], k
    for quantity, cell in (("failure_delay_t0", first[8]), ("failure_delay_t0_c1", second[8])):
        mean, se = (float(x) for x in cell.split(" ± "))
        got = summary[quantity]
        assert int(got["n"]) == 8
        # The doc rounds the mean to tens and the error to two digits.
        assert abs(float(got["mean"]) - mean) <= 5 and abs(float(got["stderr"]) - se) <= 5, (quantity, got)
