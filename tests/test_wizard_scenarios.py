"""The wizard offers the lab's own scenarios and judges the frame in the one chosen (pexpect)."""

import sys
from pathlib import Path

import pexpect

TWO = Path(__file__).parent / "labs" / "two_sines.toml"


def test_wizard_runs_a_named_scenario_of_the_lab(tmp_path):
    w = pexpect.spawn(sys.executable, ["-m", "linhydro.cli", "wizard"], cwd=str(tmp_path), encoding="utf-8",
                      timeout=600, dimensions=(40, 200))
    w.expect(r"Lab \(built-in name or TOML file\) \[seed_baseline\]: ")
    w.sendline(str(TWO))
    w.expect(r"Disturbing loadframe.*\[frameA\]: ")       # no frame steps: the first one
    w.sendline("")
    w.expect(r"Disturbed loadframe.*\[frameB\]: ")
    w.sendline("")
    w.expect(r"Scenario \(baseline, a_steps, or a scenario file\) \[baseline\]: ")
    w.sendline("nosuch")                                   # explained and asked again
    w.expect("not a scenario")
    w.expect(r"Scenario .*: ")
    w.sendline("a_steps")
    w.expect(r"Target \[frameB error < 1 %\]: ")
    w.sendline("frameA error < 1 %")                       # frameA steps in a_steps: nothing to judge there
    w.expect("runs no sine or profile")
    w.expect(r"Target .*: ")
    w.sendline("frameB error < 2 %")                       # a_steps gives frameB 0.92 %: met as it stands
    for prompt, answer in ((r"Budget.*: ", ""), (r"Methods.*: ", "rc"), (r"Put filters at.*: ", "frameA"),
                           (r"Largest drop.*: ", "")):
        w.expect(prompt)
        w.sendline(answer)
    w.expect("nothing to buy")
    w.expect(pexpect.EOF)
    w.close()
    assert w.exitstatus == 0
