"""Study archives (gouge.sweep.archive): packing a sweep folder and
unpacking it gives every kept file back byte for byte; a sweep resumed from
an unpacked archive runs only what had not finished; an archive that is cut
off or damaged is refused with the file and the line named."""
import gzip
import json
import subprocess
import sys
from pathlib import Path

import pytest

from gouge import sweep
from gouge.sweep.archive import CASE_FILES, SWEEP_FILES, pack, unpack
from gouge.sweep.archive_lines import ArchiveError
from gouge.sweep.files import write_json_atomic
from sweep_support import steady_spec

ROOT = Path(__file__).resolve().parents[2]
IDS = ["0123456789abcdef", "fedcba9876543210"]


def written_sweep(folder: Path) -> Path:
    """A sweep folder as the engine leaves it (no server needed): two cases,
    one done, one failed, and a results.json whose JSON is not in
    write_json_atomic's form (it must come back as it was, too)."""
    folder.mkdir(parents=True)
    write_json_atomic(folder / "sweep.json", {"spec": {"name": "tiny"}, "name": "tiny", "axes": [], "cases": IDS})
    write_json_atomic(folder / "report.json", {"ran": IDS, "skipped": [], "failed": {IDS[1]: "boom"}})
    for seed, case_id in enumerate(IDS, start=1):
        case = folder / "cases" / case_id
        case.mkdir(parents=True)
        write_json_atomic(case / "case.json", {"id": case_id, "axes": {}, "seed": seed,
                                               "server": {"version": "0.1.0", "build": "9bd99993e7926b5c"}})
        write_json_atomic(case / "scene.json", {"name": "tiny", "grains": {"seed": seed}})
        write_json_atomic(case / "status.json", {"state": "done" if seed == 1 else "failed", "error": None})
        (case / "protocol.log").write_text("[2026-12-23T20:29:30+00:00] attempt 1\n")
        (case / "run.h5").write_bytes(b"not kept")
    (folder / "cases" / IDS[0] / "results.json").write_text(
        '{"state_hash": "2dc06326dec0f061", "scalars": {"mu_static": 0.32258064516129026}}')
    return folder


def kept_files(folder: Path) -> dict:
    names = [folder / n for n in SWEEP_FILES] + [p for p in folder.glob("cases/*/*") if p.name in CASE_FILES]
    return {str(p.relative_to(folder)): p.read_bytes() for p in names if p.is_file()}


@pytest.mark.parametrize("suffix", [".jsonl", ".jsonl.gz"])
def test_pack_then_unpack_gives_every_kept_file_back_byte_for_byte(tmp_path, suffix):
    source = written_sweep(tmp_path / "sweep")
    header = pack(source, tmp_path / f"study{suffix}")
    assert header["cases"] == 2 and header["sweeps"] == {".": "tiny"}
    unpack(tmp_path / f"study{suffix}", tmp_path / "back")
    assert kept_files(tmp_path / "back") == kept_files(source)
    assert not (tmp_path / "back" / "cases" / IDS[0] / "run.h5").exists()
    # The same cases give the same archive bytes (no time stamp in the gzip header).
    pack(tmp_path / "back", tmp_path / f"again{suffix}")
    assert (tmp_path / f"again{suffix}").read_bytes() == (tmp_path / f"study{suffix}").read_bytes()


def test_each_case_line_names_what_a_table_needs(tmp_path):
    pack(written_sweep(tmp_path / "sweep"), tmp_path / "study.jsonl")
    lines = [json.loads(line) for line in (tmp_path / "study.jsonl").read_text().splitlines()]
    case = next(r for r in lines if r.get("kind") == "case")
    assert (case["id"], case["seed"], case["state"], case["state_hash"], case["build"]) == \
        (IDS[0], 1, "done", "2dc06326dec0f061", "9bd99993e7926b5c")


def test_a_committed_archive_unpacks_and_packs_again_to_its_own_bytes(tmp_path):
    archive = ROOT / "studies" / "accuracy-presets.jsonl.gz"
    read = unpack(archive, tmp_path / "study")
    assert read.header["cases"] == 72 and (tmp_path / "study" / "loop-wet" / "sweep.json").is_file()
    pack(tmp_path / "study", tmp_path / "again.jsonl.gz")
    assert (tmp_path / "again.jsonl.gz").read_bytes() == archive.read_bytes()


def test_a_sweep_resumed_from_an_unpacked_archive_runs_only_the_unfinished(tmp_path, cache_dir):
    quiet = dict(progress=False, figures=False, cache=str(cache_dir), printer=lambda line: None)
    first = sweep.run(steady_spec(seeds=[1]), tmp_path / "first", sweep.Cluster(workers=1), **quiet)
    assert first.ok and len(first.ran) == 1
    pack(tmp_path / "first", tmp_path / "study.jsonl.gz")
    unpack(tmp_path / "study.jsonl.gz", tmp_path / "elsewhere")
    before = kept_files(tmp_path / "elsewhere")
    report = sweep.run(steady_spec(seeds=[1, 2]), tmp_path / "elsewhere", sweep.Cluster(workers=1), **quiet)
    assert report.ok and report.skipped == first.ran and len(report.ran) == 1
    assert report.ran[0] not in first.ran
    after = kept_files(tmp_path / "elsewhere")
    assert all(after[name] == data for name, data in before.items() if name.startswith("cases/"))


def cut(path: Path, keep: float) -> None:
    data = path.read_bytes()
    path.write_bytes(data[:int(len(data) * keep)])


def test_a_cut_off_compressed_archive_names_the_file_and_line(tmp_path):
    pack(written_sweep(tmp_path / "sweep"), tmp_path / "study.jsonl.gz")
    cut(tmp_path / "study.jsonl.gz", 0.6)
    with pytest.raises(ArchiveError, match=r"study\.jsonl\.gz, line \d+: the file breaks off or is corrupt"):
        unpack(tmp_path / "study.jsonl.gz", tmp_path / "back")


def test_an_archive_cut_at_the_end_of_a_line_says_it_is_truncated(tmp_path):
    pack(written_sweep(tmp_path / "sweep"), tmp_path / "study.jsonl")
    lines = (tmp_path / "study.jsonl").read_text().splitlines(keepends=True)
    (tmp_path / "study.jsonl").write_text("".join(lines[:-1]))
    with pytest.raises(ArchiveError, match=r"study\.jsonl: ends after line 3 with 1 cases, but its header "
                                           r"\(line 1\) says cases = 2: the file is truncated"):
        unpack(tmp_path / "study.jsonl", tmp_path / "back")
    (tmp_path / "study.jsonl").write_text("".join(lines)[:-40])
    with pytest.raises(ArchiveError, match=r"study\.jsonl, line 4: the line is cut off"):
        unpack(tmp_path / "study.jsonl", tmp_path / "back")


@pytest.mark.parametrize("line, damage, message", [
    (3, lambda text: text[:50] + "#" + text[51:], r"line 3: not a JSON line"),
    (1, lambda text: text.replace('"gouge-study-archive"', '"other"'), r'line 1: format = "other"; allowed'),
    (3, lambda text: text.replace(IDS[0], "xyz"), r'line 3: id = "xyz"; allowed: a case id'),
    (4, lambda text: text.replace('"sweep":"."', '"sweep":"../up"'), r"line 4: sweep = \"../up\"; allowed"),
])
def test_a_damaged_line_is_refused_naming_the_file_the_line_and_the_field(tmp_path, line, damage, message):
    pack(written_sweep(tmp_path / "sweep"), tmp_path / "study.jsonl")
    lines = (tmp_path / "study.jsonl").read_text().splitlines(keepends=True)
    lines[line - 1] = damage(lines[line - 1])
    (tmp_path / "study.jsonl").write_text("".join(lines))
    with pytest.raises(ArchiveError, match=r"study\.jsonl, " + message):
        unpack(tmp_path / "study.jsonl", tmp_path / "back")
    assert not (tmp_path / "back").exists()  # nothing is written from an archive that does not read


def test_unpacking_over_a_different_file_is_refused_and_names_it(tmp_path):
    pack(written_sweep(tmp_path / "sweep"), tmp_path / "study.jsonl")
    unpack(tmp_path / "study.jsonl", tmp_path / "back")
    unpack(tmp_path / "study.jsonl", tmp_path / "back")  # the same bytes: nothing to do
    status = tmp_path / "back" / "cases" / IDS[1] / "status.json"
    status.write_text("{}\n")
    with pytest.raises(ArchiveError, match=f"{status}: differs from"):
        unpack(tmp_path / "study.jsonl", tmp_path / "back")


def test_the_command_ends_a_damaged_archive_in_one_line(tmp_path):
    pack(written_sweep(tmp_path / "sweep"), tmp_path / "study.jsonl.gz")
    cut(tmp_path / "study.jsonl.gz", 0.5)
    r = subprocess.run([sys.executable, "-m", "gouge", "study", "unpack", str(tmp_path / "study.jsonl.gz"),
                        str(tmp_path / "back")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert r.stderr.startswith(f"gouge study unpack: {tmp_path / 'study.jsonl.gz'}, line ")
    with gzip.open(tmp_path / "study.jsonl.gz") as f, pytest.raises(EOFError):
        f.read()


def test_the_command_packs_and_unpacks(tmp_path):
    written_sweep(tmp_path / "sweep")
    for args in (["pack", str(tmp_path / "sweep"), str(tmp_path / "s.jsonl.gz")],
                 ["unpack", str(tmp_path / "s.jsonl.gz"), str(tmp_path / "back")]):
        r = subprocess.run([sys.executable, "-m", "gouge", "study", *args], capture_output=True, text=True,
                           timeout=60)
        assert r.returncode == 0, r.stderr
        assert "2 cases of 1 sweep(s): tiny" in r.stdout
    r = subprocess.run([sys.executable, "-m", "gouge", "study", "pack", str(tmp_path / "sweep")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "give FOLDER ARCHIVE" in r.stderr
    r = subprocess.run([sys.executable, "-m", "gouge", "study", "tables", str(tmp_path / "s.jsonl.gz")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--out DIR" in r.stderr


def test_the_tables_of_a_sweep_archive_are_the_sweep_tables_of_its_folder(tmp_path):
    pack(written_sweep(tmp_path / "sweep"), tmp_path / "s.jsonl.gz")
    r = subprocess.run([sys.executable, "-m", "gouge", "study", "tables", str(tmp_path / "s.jsonl.gz"),
                        "--out", str(tmp_path / "tables"), "--no-figures"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    cases = (tmp_path / "tables" / "cases.csv").read_text().splitlines()
    assert cases[0].startswith("case_id,seed,state") and "mu_static" in cases[0]
    assert cases[1].startswith(f"{IDS[0]},1,done") and "0.32258064516129026" in cases[1]
    summary = (tmp_path / "tables" / "summary.csv").read_text()
    assert "mu_static,1,1,0.32258064516129026" in summary
