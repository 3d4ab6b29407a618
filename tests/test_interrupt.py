"""Ctrl-C in a real pseudo-terminal (pexpect): "linhydro: interrupted", exit code 130, no traceback.

The terminal sends SIGINT to every process of the command (``design``'s process-pool workers too),
as a user's Ctrl-C does.  How long each takes to end is measured and reported by hand (README), not
asserted here: a loaded machine would make any bound flaky.
"""

import sys
import time

import pexpect
import pytest


def _spawn(cwd, *args: str) -> pexpect.spawn:
    # codec_errors: the terminal's "^C" can land inside a progress bar's multi-byte character
    return pexpect.spawn(sys.executable, ["-m", "linhydro.cli", *args], cwd=str(cwd), encoding="utf-8",
                         codec_errors="replace", timeout=600, dimensions=(40, 200))


def _interrupt(child: pexpect.spawn) -> str:
    """Send Ctrl-C, wait for the end; the output after the last expect."""
    child.sendintr()
    child.expect(pexpect.EOF)
    out = child.before
    child.close()
    return out


def _assert_interrupted(child: pexpect.spawn, out: str) -> None:
    assert child.signalstatus is None, f"killed by signal {child.signalstatus}: {out[-2000:]}"
    assert child.exitstatus == 130, out[-2000:]
    assert "linhydro: interrupted" in out
    assert "Traceback" not in out and "linhydro: error" not in out


@pytest.mark.parametrize("delay", [1.0, 3.0])     # importing the models; loading the kernel or simulating
def test_ctrl_c_in_check(tmp_path, delay):
    child = _spawn(tmp_path, "check", "seed_baseline")
    time.sleep(delay)
    if not child.isalive():
        pytest.skip(f"check ended within {delay} s, before the interrupt")
    out = _interrupt(child)
    _assert_interrupted(child, out)


def test_ctrl_c_in_design_while_screening(tmp_path):
    child = _spawn(tmp_path, "design", "seed_baseline", "--target", "lf2 error < 1 %")
    child.expect("linear screening")
    out = _interrupt(child)
    _assert_interrupted(child, out)
    assert "interrupted: the results so far are kept" in out


def test_ctrl_c_in_design_keeps_the_confirmed_designs(tmp_path):
    child = _spawn(tmp_path, "design", "seed_baseline", "--target", "lf2 error < 1 %")
    child.expect(r"nonlinear checks: +[1-9]\d*%")       # at least one candidate confirmed
    out = _interrupt(child)
    _assert_interrupted(child, out)
    assert "interrupted: the results so far are kept" in out
    rows = [line for line in out.splitlines() if line.strip().startswith(("close-coupled (", "rc ("))]
    assert rows and all(line.rstrip().endswith(("yes", "no")) for line in rows)


@pytest.mark.parametrize("answers", [(), ("", "", "")])   # at the first prompt; at the scenario's
def test_ctrl_c_at_a_wizard_prompt(tmp_path, answers):
    child = _spawn(tmp_path, "wizard")
    child.expect(r"Lab \(built-in name or TOML file\) \[seed_baseline\]: ")
    for answer in answers:
        child.sendline(answer)
        child.expect(r"\]: ")
    out = _interrupt(child)
    _assert_interrupted(child, out)


def test_ctrl_c_in_the_wizards_search(tmp_path):
    child = _spawn(tmp_path, "wizard")
    child.expect(r"Lab .*: ")
    child.sendline("")
    for _ in range(8):                    # loadframes, scenario, target, budget, methods, where, drop
        i = child.expect([r"\]: ", "linear screening"])
        if i == 1:
            break
        child.sendline("")
    else:
        child.expect("linear screening")
    out = _interrupt(child)
    _assert_interrupted(child, out)


def test_end_of_input_at_a_wizard_prompt_is_one_sentence(tmp_path):
    child = _spawn(tmp_path, "wizard")
    child.expect(r"Lab .*: ")
    child.sendeof()
    child.expect(pexpect.EOF)
    out = child.before
    child.close()
    assert child.exitstatus == 2, out
    assert "linhydro: error: no answer: the input ended." in out and "Traceback" not in out
