"""The command blocks of README.md, as written, for the test that runs them."""
import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"


def blocks(language: str):
    """(line number, text) of each ```language block of the README."""
    text = README.read_text()
    found = []
    for match in re.finditer(rf"^```{language}\n(.*?)^```", text, re.S | re.M):
        found.append((text[:match.start()].count("\n") + 1, match.group(1)))
    return found


def commands(block: str):
    """Each line of a shell block as (argv, in the background?), comments dropped."""
    out = []
    for line in block.splitlines():
        words = shlex.split(line, comments=True)
        if not words:
            continue
        background = words[-1] == "&"
        out.append((words[:-1] if background else words, background))
    return out
