"""Long commands show progress on a terminal (issue 15 item 6): the calibration loop's rounds."""

import subprocess
import sys

import pexpect
import pytest


@pytest.mark.slow
def test_the_loop_shows_each_rounds_signatures_on_a_terminal_and_not_in_json(tmp_path):
    data = tmp_path / "data.csv"
    r = subprocess.run([sys.executable, "-m", "linhydro.cli", "synth", "seed_baseline", "--hidden",
                        "accumulator.acc_lf2.precharge=1400 psi", "--t-end", "1 s", "-o", str(data)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    args = ["-m", "linhydro.cli", "calibrate", "--lab", "seed_baseline", "--data", str(data), "--no-fit"]
    child = pexpect.spawn(sys.executable, args, cwd=str(tmp_path), encoding="utf-8", codec_errors="replace",
                          timeout=900, dimensions=(40, 200))
    child.expect(r"round \d+: signatures")
    child.expect(pexpect.EOF)
    child.wait()
    child.close()
    assert child.exitstatus == 0
    js = subprocess.run([sys.executable, *args, "--json"], capture_output=True, text=True, timeout=900, cwd=tmp_path)
    assert js.returncode == 0 and "signatures" not in js.stderr      # no bars where a program reads the output
