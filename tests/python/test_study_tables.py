"""The accuracy tables of docs/accuracy.md whose cases are committed are
rebuilt from their study archives by the command the doc names after each
(`gouge study tables ARCHIVE --out DIR --speeds ...`): every number the doc
shows is the rebuilt one to the digits it shows, every mark (✓ within the
tolerance, ✗ beyond it) is the rebuilt one, and the doc has no other row."""
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

from gouge.studies import accuracy

ROOT = Path(__file__).resolve().parents[2]
SPEEDS = ROOT / "docs" / "figures" / "accuracy" / "speeds.json"
DOC = ROOT / "docs" / "accuracy.md"

# (archive, member, the line the table follows, whether the doc marks its cells)
TABLES = [("accuracy.jsonl.gz", "delay-low-k", "**delay-low-k**", True),
          ("accuracy.jsonl.gz", "loop-wet", "**loop-wet**", True),
          ("accuracy-presets.jsonl.gz", "loop-wet", "The presets' wet loops at 24 packings", False)]

# The doc's setting labels: "preset fast", "n_f 2", "spacing 1.5 d̄", ...
LABEL_KEYS = {"preset": "accuracy", "model": "fluid.model", "n_f": "fluid.n_f", "spacing": "fluid.spacing",
              "c_dt": "integration.c_dt"}
CELL = re.compile(r"^(?P<value>[-+\d.e]+) ± (?P<se>[-+\d.e]+)(?: (?:%|t0))?(?: (?P<mark>[✓✗]))?$")


def documented_table(anchor: str):
    """The rows (lists of cells) of the first table after the line that
    starts with ``anchor``, and the lines that follow the table."""
    lines = DOC.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(anchor))
    head = next(i for i in range(start, len(lines)) if lines[i].startswith("| setting |"))
    end = next(i for i in range(head, len(lines)) if not lines[i].startswith("|"))
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in lines[head + 2:end]]
    return rows, lines[end:end + 4]


def setting_of(label: str) -> str:
    """The doc's label as accuracy.setting_label names the setting."""
    if label == "reference":
        return label
    word, value = label.removesuffix(" d̄").split(" ")
    key = LABEL_KEYS[word]
    try:
        return accuracy.setting_label(key, float(value))
    except ValueError:
        return accuracy.setting_label(key, value)


def agrees(shown: str, value: float) -> bool:
    """``value`` rounds to ``shown`` at the last digit shown (an integer's
    trailing zeros are not digits: 1160 is 116 tens)."""
    number = float(shown)
    if "e" in shown:
        mantissa = shown.split("e")[0]
        digits = len(mantissa.split(".")[1]) if "." in mantissa else 0
        unit = 10.0 ** (int(shown.split("e")[1]) - digits)
    elif "." in shown:
        unit = 10.0 ** -len(shown.split(".")[1])
    else:
        unit = 10.0 ** (len(shown) - len(shown.rstrip("0"))) if shown.strip("0") else 1.0
    return math.isfinite(value) and abs(value - number) <= 0.5 * unit * (1 + 1e-9)


def mark_of(row: dict) -> str:
    # format_markdown's rule.
    if row["within"]:
        return "✓"
    return "✗" if row["error"] - row["error_stderr"] > row["tolerance"] else ""


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory):
    """The rows each archive's documented command writes (accuracy.json)."""
    import json

    out = {}
    for archive in sorted({t[0] for t in TABLES}):
        folder = tmp_path_factory.mktemp(archive.split(".")[0])
        r = subprocess.run([sys.executable, "-m", "gouge", "study", "tables", str(ROOT / "studies" / archive),
                            "--out", str(folder), "--speeds", str(SPEEDS), "--no-figures"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        out[archive] = json.loads((folder / "accuracy.json").read_text())
    return out


@pytest.mark.parametrize("archive, member, anchor, marked", TABLES, ids=[f"{t[0]}:{t[1]}" for t in TABLES])
def test_a_documented_table_is_what_its_archive_gives(rebuilt, archive, member, anchor, marked):
    rows, after = documented_table(anchor)
    assert any(f"gouge study tables studies/{archive}" in line for line in after), \
        f"the table after {anchor!r} names its archive and command"
    observables = list(next(m for m in accuracy.BATTERY if m.name == member).observables)
    mine = [r for r in rebuilt[archive] if r["member"] == member]
    settings = {accuracy.setting_label(r["knob"], r["value"]) for r in mine}
    assert sorted(setting_of(cells[0]) for cells in rows) == sorted(settings)
    for cells in rows:
        setting, *values, speedup = cells
        assert len(values) == len(observables), setting
        for text, observable in zip(values, observables):
            r = next(x for x in mine if x["observable"] == observable
                     and accuracy.setting_label(x["knob"], x["value"]) == setting_of(setting))
            cell = CELL.match(text)
            assert cell, f"{setting}, {observable}: {text!r}"
            if setting == "reference":
                value, se = r["mean"], r["stderr"]
            else:
                scale = 100.0 if r["relative"] else 1.0
                value, se = scale * r["error"], scale * r["error_stderr"]
                if marked:
                    assert (cell["mark"] or "") == mark_of(r), f"{setting}, {observable}: {text}"
            assert agrees(cell["value"], value), f"{setting}, {observable}: {text} against {value}"
            assert agrees(cell["se"], se), f"{setting}, {observable}: {text} against ± {se}"
        assert agrees(speedup, next(x for x in mine if accuracy.setting_label(x["knob"], x["value"])
                                    == setting_of(setting))["speedup"]), f"{setting}: speed-up {speedup}"
