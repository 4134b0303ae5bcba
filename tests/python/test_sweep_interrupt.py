"""Ctrl-C on a sweep: one clean line saying how to resume (no tracebacks from
the cluster's workers), and the next run's first line counts the cases it
resumes from a checkpoint."""
import os
import re
import signal

from sweep_support import (run_sweep, running_with_checkpoint, start_sweep, steady_spec,
                           wait_for, write_spec)


def test_ctrl_c_prints_one_resume_hint_and_the_rerun_counts_resumable_cases(tmp_path, cache_dir):
    spec = write_spec(tmp_path, steady_spec(hold=3000.0, taus=(0.4, 0.45), seeds=[1, 2]))
    out = tmp_path / "out"
    driver = start_sweep(spec, out, cache_dir, "--workers", "2")
    try:
        wait_for(lambda: running_with_checkpoint(out), timeout=180, what="a checkpoint")
        os.killpg(driver.pid, signal.SIGINT)  # what a terminal's Ctrl-C sends: the whole group
        output, _ = driver.communicate(timeout=120)
    finally:
        if driver.poll() is None:
            os.killpg(driver.pid, signal.SIGKILL)
    assert driver.returncode == 130, output
    assert "Traceback" not in output and "KeyboardInterrupt" not in output, output
    hints = [line for line in output.splitlines() if "resumes" in line]
    assert len(hints) == 1 and hints[0].startswith("gouge sweep: interrupted"), output

    code, output = run_sweep(spec, out, cache_dir, "--workers", "1")
    assert code == 0, output
    header = re.search(r"(\d+) to run, (\d+) of them resumed from a checkpoint", output.splitlines()[0])
    assert header and 1 <= int(header.group(2)) <= int(header.group(1)), output
