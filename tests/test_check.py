"""``linhydro check`` judges the frame its target names and reports every sine frame's own measures.

The lab (``tests/labs/three_frames.toml``) has three loadframes on one pump: frameA steps, frameB
and frameC run sines, and frameC -- the judged frame -- is the last in the file.  The reference for
frameC's measures is an independent run of the same lab with frameC moved before frameB, where it
is the first sine frame (the frame the check judged before it took a target's frame).
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

LAB = Path(__file__).parent / "labs" / "three_frames.toml"
PSI = 6894.757293168361
#: the two runs differ only in the order of the states; at rtol 1e-5 a cycle amplitude moves by
#: about 1e-5 of itself, i.e. ~1e-3 % of the command: 0.02 percentage points is 20 times that
ERR_TOL = 0.02
#: the lock-in ripple, relative
RIPPLE_RTOL = 0.01


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "linhydro.cli", *args], capture_output=True, text=True,
                          timeout=900, cwd=cwd)


def _reordered(tmp_path):
    """The same lab with frameC's [[loadframe]] table moved before frameB's."""
    text = LAB.read_text()
    head, rest = text.split('[[loadframe]]\nname = "frameB"', 1)
    b_block, rest = rest.split('[[loadframe]]\nname = "frameC"', 1)
    c_block, tail = rest.split("[[accumulator]]", 1)
    out = tmp_path / "c_first.toml"
    out.write_text(head + '[[loadframe]]\nname = "frameC"' + c_block + '[[loadframe]]\nname = "frameB"' + b_block
                   + "[[accumulator]]" + tail)
    return out


def _err(m):
    return max(abs(m["tracking_error_min_percent"]), abs(m["tracking_error_max_percent"]))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("three")
    c_first = _reordered(tmp)
    out = {}
    for key, args in (("target_c", (str(LAB), "--target", "frameC error < 1.5 %")),
                      ("default", (str(LAB),)),
                      ("c_first", (str(c_first),))):
        r = run("check", *args, "--t-end", "4", "--json")
        assert r.returncode in (0, 1), r.stderr
        out[key] = json.loads(r.stdout)
    return out


def test_the_reordered_lab_really_puts_frame_c_first(tmp_path):
    from linhydro.lab import load_lab

    names = [lf.name for lf in load_lab(_reordered(tmp_path)).loadframes]
    assert names == ["frameA", "frameC", "frameB"]
    assert [lf.name for lf in load_lab(LAB).loadframes] == ["frameA", "frameB", "frameC"]


def test_check_judges_the_target_frame_not_the_first_sine(runs):
    got, ref, first = runs["target_c"], runs["c_first"], runs["default"]
    assert got["disturbed"] == "frameC" and ref["disturbed"] == "frameC" and first["disturbed"] == "frameB"
    # frameC's own measures, as the run with frameC first measures them
    assert _err(got["measures"]) == pytest.approx(_err(ref["measures"]), abs=ERR_TOL)
    assert got["measures"]["ripple_amplitude"] == pytest.approx(ref["measures"]["ripple_amplitude"],
                                                                rel=RIPPLE_RTOL)
    assert got["measures"]["ripple_frequency"] == 16.0          # twice frameC's 8 Hz
    # ... and not frameB's, which are far apart (the test could tell them apart)
    assert abs(_err(first["measures"]) - _err(ref["measures"])) > 5 * ERR_TOL
    assert first["measures"]["ripple_amplitude"] > 3 * ref["measures"]["ripple_amplitude"]
    # the verdict reads frameC
    assert got["target"]["loadframe"] == "frameC" and got["target"]["measured"] == pytest.approx(
        _err(ref["measures"]), abs=ERR_TOL)
    assert got["pass"] == (_err(got["measures"]) < 1.5)


def test_check_reports_every_sine_frame(runs):
    for rep in runs.values():
        assert sorted(rep["frames"]) == ["frameB", "frameC"]          # frameA steps: no sine to judge
    got, first = runs["target_c"], runs["default"]
    # each frame's entry is that frame's own: the judged frame's full measures in either run
    for rep, judged in ((got, "frameC"), (first, "frameB")):
        fr = rep["frames"][judged]
        assert fr["max_abs_error_percent"] == pytest.approx(_err(rep["measures"]), rel=1e-12)
        assert fr["ripple_amplitude"] == pytest.approx(rep["measures"]["ripple_amplitude"], rel=1e-12)
    # the same run gives both frames; judging another frame changes nothing of the run
    for name in ("frameB", "frameC"):
        assert got["frames"][name]["ripple_amplitude"] == pytest.approx(first["frames"][name]["ripple_amplitude"],
                                                                        rel=1e-9)
    assert got["frames"]["frameB"]["ripple_frequency"] == 10.0 and got["frames"]["frameC"]["ripple_frequency"] == 16.0


@pytest.mark.parametrize("target, words", [
    ("frameA error < 1 %", "runs no sine"),
    ("frameZ error < 1 %", "frameZ"),
    ("frameC attenuation >= 3 dB at 16 Hz", "attenuation compares"),
    ("frameC error < 1 cats", "not a target"),
])
def test_check_refuses_a_target_it_cannot_judge(target, words):
    r = run("check", str(LAB), "--t-end", "4", "--target", target)
    assert r.returncode == 2 and words in r.stderr and "--target" in r.stderr and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1


def test_a_bare_number_is_the_first_sine_frames_error_bound(runs):
    r = run("check", str(LAB), "--t-end", "4", "--json", "--target", "0.5")
    rep = json.loads(r.stdout)
    assert rep["target"]["loadframe"] == "frameB" and rep["target"]["value"] == 0.5
    assert rep["pass"] == (_err(rep["measures"]) < 0.5) and r.returncode == (0 if rep["pass"] else 1)
