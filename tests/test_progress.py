"""Long commands show progress on a terminal (issue 15 item 6): the calibration loop's rounds, and a
report's runs and sections (``linhydro report``; the wizard's report step calls the same builder)."""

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
    # seen: end it there (Ctrl-C, exit 130; tests/test_interrupt.py checks that in depth) rather
    # than wait out the whole loop -- the --json run below does that, once
    child.sendintr()
    child.expect("interrupted")
    child.expect(pexpect.EOF)
    child.wait()
    child.close()
    assert child.exitstatus == 130
    js = subprocess.run([sys.executable, *args, "--json"], capture_output=True, text=True, timeout=900, cwd=tmp_path)
    assert js.returncode == 0 and "signatures" not in js.stderr      # no bars where a program reads the output


@pytest.mark.slow
def test_report_shows_its_runs_and_sections_on_a_terminal_and_nothing_when_piped(tmp_path):
    # a terminal: the labs' analyses and runs, then each section (its figures) and the file
    args = ["-m", "linhydro.cli", "report", "seed_baseline", "--format", "html", "-o", str(tmp_path / "tty")]
    child = pexpect.spawn(sys.executable, args, cwd=str(tmp_path), encoding="utf-8", codec_errors="replace",
                          timeout=600, dimensions=(40, 200))
    child.expect(r"report: analysis and runs")
    child.expect(r"report: sections and files.*\d+/\d+")
    child.expect(r"wrote .*report\.html")
    child.expect(pexpect.EOF)
    child.wait()
    child.close()
    assert child.exitstatus == 0
    # piped (a program reads it): no bars; the linear-only report is enough to show that
    r = subprocess.run([sys.executable, "-m", "linhydro.cli", "report", "seed_baseline", "--format", "html",
                        "--linear-only", "-o", str(tmp_path / "pipe")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "report:" not in r.stderr and "wrote" in r.stdout
