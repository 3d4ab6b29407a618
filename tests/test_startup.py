"""Start-up: what ``linhydro --help``, ``--version``, ``examples`` and a wrong lab file import.

Measured as the import graph (``python -X importtime``, ``sys.modules``), not as time: these must
not load python-control, scipy.signal, numba or matplotlib (together about 3 s on a quiet core),
and those that need no unit must not load pint (about 1 s with its registry).
"""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from linhydro.lab import example_path

ROOT = Path(__file__).resolve().parents[1]

#: the modules no start-up path may import (any submodule of the first three counts too)
HEAVY = ("control", "numba", "matplotlib", "scipy.signal")


def _imported(*args: str, cwd: Path | None = None) -> tuple[set[str], subprocess.CompletedProcess]:
    """The modules ``python -X importtime ARGS`` imports, parsed from its report on stderr."""
    r = subprocess.run([sys.executable, "-X", "importtime", *args], capture_output=True, text=True,
                       cwd=cwd, timeout=600)
    names = set()
    for line in r.stderr.splitlines():
        if line.startswith("import time:") and line.count("|") == 2:
            name = line.rsplit("|", 1)[1].strip()
            if name != "package":                     # the report's header line
                names.add(name)
    return names, r


def _heavy(names: set[str], also: tuple[str, ...] = ()) -> list[str]:
    return sorted(n for n in names for h in HEAVY + also if n == h or n.startswith(h + "."))


def test_the_parser_sees_heavy_imports():
    """The method itself: importing the network is seen to import python-control and scipy.signal."""
    names, r = _imported("-c", "import linhydro.network")
    assert r.returncode == 0, r.stderr[-2000:]
    assert {"control", "scipy.signal", "linhydro.network"} <= names


def test_import_linhydro_cli_loads_nothing_heavy():
    r = subprocess.run([sys.executable, "-c", "import linhydro.cli, sys; print(sorted(sys.modules))"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    modules = set(eval(r.stdout))                     # a printed list of str
    assert "linhydro.cli" in modules and "click" in modules
    assert _heavy(modules, also=("pint", "numpy", "scipy")) == []


@pytest.mark.parametrize("args", [("--version",), ("--help",), ("check", "--help")])
def test_version_and_help_load_nothing_heavy(args):
    names, r = _imported("-m", "linhydro.cli", *args)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "linhydro.errors" in names and "click" in names     # (-m runs linhydro.cli as __main__)
    assert _heavy(names, also=("pint", "numpy", "scipy")) == []


def test_version_is_the_projects():
    names, r = _imported("-m", "linhydro.cli", "--version")
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert r.stdout.strip().endswith(f"version {version}")
    import linhydro

    assert linhydro.__version__ == version


def test_examples_needs_no_units():
    names, r = _imported("-m", "linhydro.cli", "examples")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "seed_baseline " in r.stdout and "Two loadframes on one 30 gpm HPU" in r.stdout
    assert _heavy(names, also=("pint",)) == []


def _lab_file(tmp_path: Path, old: str, new: str) -> Path:
    text = example_path("seed_baseline").read_text()
    assert old in text
    p = tmp_path / "lab.toml"
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize("command", [
    ("analyze",), ("bode", "--from", "lf1.command", "--to", "lf2.error", "-o", "x.png"), ("check",),
    ("design", "--target", "lf2 error < 1 %"), ("report", "-o", "rep")])
@pytest.mark.parametrize("case", ["missing file", "wrong unit", "no [hpu]"])
def test_a_wrong_lab_is_refused_before_the_models_load(tmp_path, command, case):
    if case == "missing file":
        lab, words, pint_ok = "missing.toml", "does not exist", False
    elif case == "wrong unit":
        lab, words, pint_ok = str(_lab_file(tmp_path, '"3000 psi"', '"3000 psx"')), "hpu.set_pressure", True
    else:
        lab, words, pint_ok = str(_lab_file(tmp_path, "[hpu]", "[hpu_typo]")), "hpu", False
    names, r = _imported("-m", "linhydro.cli", command[0], lab, *command[1:], cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert "linhydro.lab" in names
    assert _heavy(names, also=() if pint_ok else ("pint",)) == []


def test_pint_is_imported_on_the_first_quantity():
    code = ("import sys\nfrom linhydro import units\nassert 'pint' not in sys.modules\n"
            "print(units.to_si('3000 psi', 'Pa', 'x'))\nassert 'pint' in sys.modules\n"
            "assert units.UREG is units.registry()\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert float(r.stdout) == pytest.approx(3000 * 6894.757, rel=1e-6)


def test_the_package_names_are_imported_on_first_use():
    code = ("import sys, linhydro\nassert 'linhydro.network' not in sys.modules\n"
            "from linhydro import Lab, LabError, Network, list_examples, load_lab\n"
            "import linhydro.errors, linhydro.lab, linhydro.network\n"
            "assert Network is linhydro.network.Network and load_lab is linhydro.lab.load_lab\n"
            "assert Lab is linhydro.lab.Lab and LabError is linhydro.errors.LabError\n"
            "assert list_examples is linhydro.lab.list_examples\n"
            "assert set(linhydro.__all__) <= set(dir(linhydro))\n"
            "try:\n    linhydro.no_such_name\nexcept AttributeError as e:\n    print(e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "no attribute 'no_such_name'" in r.stdout


def test_a_command_reads_its_lab_once(monkeypatch):
    """The early check and the command's body share one read of the lab file."""
    from click.testing import CliRunner

    import linhydro.lab
    from linhydro.cli import cli

    calls = []
    real = linhydro.lab.load_lab

    def counting(ref):
        calls.append(ref)
        return real(ref)

    monkeypatch.setattr(linhydro.lab, "load_lab", counting)
    r = CliRunner().invoke(cli, ["analyze", "seed_baseline", "--json"])
    assert r.exit_code == 0, r.output
    assert calls == ["seed_baseline"]


def test_the_reports_names_are_imported_on_first_use():
    code = ("import sys, reports.pdf\nassert 'reports.build' not in sys.modules\n"
            "assert 'matplotlib' not in sys.modules\n"
            "from reports import FILE_NAMES, FORMATS, SECTION_TITLES, build_report, section_titles\n"
            "import reports.build, reports.document\n"
            "assert build_report is reports.build.build_report and FORMATS is reports.build.FORMATS\n"
            "assert SECTION_TITLES is reports.document.SECTION_TITLES\n"
            "assert set(reports.__all__) <= set(dir(reports))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr



def test_a_cold_simulator_cache_is_told_from_a_warm_one(tmp_path):
    # after a simulation the kernel and its integrator are compiled on disk; an empty cache
    # directory (a fresh install) is not, and the command line then says it will compile first
    from linhydro.lab import load_lab
    from nonlinear import kernel
    from nonlinear.model import simulate

    simulate(load_lab("seed_tuning_rig"), 0.01)
    assert kernel.compiled_and_cached()
    assert not kernel.compiled_and_cached(tmp_path)
