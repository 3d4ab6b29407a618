"""Ctrl-C in a real pseudo-terminal (pexpect): "linhydro: interrupted", exit code 130, no traceback.

The terminal sends SIGINT to every process of the command (``design``'s process-pool workers too),
as a user's Ctrl-C does.  How long each takes to end is measured and reported by hand (README), not
asserted here: a loaded machine would make any bound flaky.
"""

import subprocess
import sys
import time

import pexpect
import pytest


def _spawn(cwd, *args: str) -> pexpect.spawn:
    # codec_errors: the terminal's "^C" can land inside a progress bar's multi-byte character
    return pexpect.spawn(sys.executable, ["-m", "linhydro.cli", *args], cwd=str(cwd), encoding="utf-8",
                         codec_errors="replace", timeout=600, dimensions=(40, 200))


def _end(child: pexpect.spawn) -> str:
    """Wait for the end; the output after the last expect.

    ``wait()`` before ``close()``: closing while the child still exits would hang up its terminal and
    send it SIGHUP and SIGINT, a second Ctrl-C the test did not mean.
    """
    child.expect(pexpect.EOF)
    out = child.before
    child.wait()
    child.close()
    return out


def _interrupt(child: pexpect.spawn) -> str:
    """Send Ctrl-C, wait for the end; the output after the last expect."""
    child.sendintr()
    return _end(child)


def _assert_interrupted(child: pexpect.spawn, out: str) -> None:
    assert child.signalstatus is None, f"killed by signal {child.signalstatus}: {out[-2000:]}"
    assert child.exitstatus == 130, out[-2000:]
    assert "linhydro: interrupted" in out
    assert "Traceback" not in out and "linhydro: error" not in out


@pytest.mark.parametrize("delay", [1.0, 3.0])     # importing the models; loading the kernel or simulating
def test_ctrl_c_in_check(tmp_path, delay):
    # the return-lines lab: its 10 s take some 7 s of simulation (README), so at 3 s the check is
    # still running on any machine; the seed baseline's 0.2 s ended near 3 s and raced the interrupt
    child = _spawn(tmp_path, "check", "seed_baseline_return_lines")
    time.sleep(delay)
    assert child.isalive(), f"check ended within {delay} s, before the interrupt: the test needs a longer job"
    out = _interrupt(child)
    _assert_interrupted(child, out)


def test_ctrl_c_in_calibrate(tmp_path):
    # 20 s of data: the fit and the loop take far longer than the 4 s before the interrupt (2 s of
    # data had ended within 4 s, and a Ctrl-C then raced the process's own exit)
    data = tmp_path / "data.csv"
    r = subprocess.run([sys.executable, "-m", "linhydro.cli", "synth", "seed_baseline", "--hidden",
                        "accumulator.acc_lf2.precharge=1400 psi", "--t-end", "20", "-o", str(data)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    child = _spawn(tmp_path, "calibrate", "--lab", "seed_baseline", "--data", str(data), "--fit",
                   "accumulator.acc_lf2.precharge")
    time.sleep(4.0)                                        # fitting: simulations one after another
    assert child.isalive(), "calibrate ended within 4 s, before the interrupt: the test needs a longer job"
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
    out = _end(child)
    assert child.exitstatus == 2, out
    assert "linhydro: error: no answer: the input ended." in out and "Traceback" not in out


def _run_python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)


def test_an_interrupt_python_drops_is_raised_again():
    """A Ctrl-C landing in a weakref callback (importlib's, during start-up) is not lost, nor shown."""
    r = _run_python(
        "import os, signal, weakref\nfrom linhydro import cli\ncli._catch_interrupts()\n"
        "class A:\n    pass\na = A()\n"
        "def cb(ref):\n    os.kill(os.getpid(), signal.SIGINT)\n    for _ in range(1000):\n        pass\n"
        "r = weakref.ref(a, cb)\n"
        "try:\n    del a\n    for _ in range(10**9):\n        pass\n    print('not interrupted')\n"
        "except KeyboardInterrupt:\n    print('interrupted in the main code')\n")
    assert r.stdout.strip() == "interrupted in the main code", r.stdout + r.stderr
    assert "Exception ignored" not in r.stderr and "Traceback" not in r.stderr


def test_an_interrupt_that_c_code_prints_is_raised_again_not_shown():
    """A Ctrl-C landing in Python code that C code runs and then prints the error of (PyErr_Print, as
    Cython does where it cannot pass an error on; CI once showed its traceback): not shown, and
    raised again in the main code.  PyRun_SimpleString prints so."""
    r = _run_python(
        "import ctypes\nfrom linhydro import cli\ncli._catch_interrupts()\n"
        "try:\n    ctypes.pythonapi.PyRun_SimpleString(b'import os, signal\\n"
        "os.kill(os.getpid(), signal.SIGINT)\\nfor _ in range(1000): pass\\n')\n"
        "    for _ in range(10**9):\n        pass\n    print('not interrupted')\n"
        "except KeyboardInterrupt:\n    print('interrupted in the main code')\n")
    assert r.stdout.strip() == "interrupted in the main code", r.stdout + r.stderr
    assert "Traceback" not in r.stderr, r.stderr


def test_other_errors_are_still_printed_as_python_prints_them():
    r = _run_python("from linhydro import cli\ncli._catch_interrupts()\nraise ValueError('a bug')\n")
    assert r.returncode == 1 and "Traceback" in r.stderr and "ValueError: a bug" in r.stderr, r.stderr


def test_a_command_that_does_not_end_is_ended_after_the_grace():
    r = _run_python(
        "import os, signal, time\nfrom linhydro import cli\ncli.GRACE = 0.5\ncli._catch_interrupts()\n"
        "try:\n    os.kill(os.getpid(), signal.SIGINT)\n    time.sleep(600)\n"
        "except KeyboardInterrupt:\n    time.sleep(600)               # a clean-up that hangs\n")
    assert r.returncode == 130, r.stderr
    assert r.stderr.strip() == "linhydro: interrupted"
