"""Execute every notebook in ``notebooks/``; a cell that raises fails the test with its error.

Each ``notebooks/*.ipynb`` is one test case, so a new notebook is picked up without editing this
file; no notebook at all is a failure, not a vacuous pass.  Cells run in ``notebooks/`` as the
working directory with a 300 s timeout each, on a kernel called ``python3``.  Nothing is skipped:
errors are raised even from cells tagged ``raises-exception``, no ``skip-execution`` tag is
honoured, and every non-empty code cell must have run.

The kernel: the test writes a ``python3`` kernelspec for *this* interpreter into a temporary
directory (``ipykernel.kernelspec.write_kernel_spec``: argv ``[sys.executable, "-m",
"ipykernel_launcher", ...]``) and gives nbclient a kernel manager that looks only there.  The
notebooks therefore always run in the interpreter running pytest -- the one with linhydro
installed -- whatever ``python3`` kernelspecs a user or system Jupyter has registered (a stale
``~/.local/share/jupyter/kernels/python3`` of another environment would otherwise win), whatever
``python`` is on ``PATH``, and without writing to the user's home as ``python -m ipykernel install
--user`` would.  Only ``ipykernel`` (with ``nbformat`` and ``nbclient``) must be installed; the
``test`` extra installs them.  A missing one is an import error, not a skip.
"""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest
from ipykernel.kernelspec import write_kernel_spec
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import AsyncKernelManager
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError, CellTimeoutError

#: the notebooks run end to end: minutes; `.ci/run` runs them, `-m "not slow"` skips them
pytestmark = pytest.mark.slow

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL_NAME = "python3"
CELL_TIMEOUT = 300  # seconds, per cell
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


@pytest.fixture(scope="session")
def kernel_specs(tmp_path_factory: pytest.TempPathFactory) -> KernelSpecManager:
    """A kernelspec manager whose only ``python3`` is the interpreter running the tests."""
    kernels = tmp_path_factory.mktemp("kernels")
    write_kernel_spec(kernels / KERNEL_NAME)
    return KernelSpecManager(kernel_dirs=[str(kernels)])


def _cell_error(nb: nbformat.NotebookNode) -> tuple[int, str] | None:
    """(index, traceback) of the first cell with an error output, if any."""
    for i, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                return i, _ANSI.sub("", "\n".join(out.get("traceback", [])) or f"{out.ename}: {out.evalue}")
    return None


@pytest.mark.parametrize("path", NOTEBOOKS or [None],
                         ids=lambda p: p.name if p is not None else "no-notebooks")
def test_notebook_executes(path: Path | None, kernel_specs: KernelSpecManager) -> None:
    if path is None:
        pytest.fail(f"no notebooks found in {NOTEBOOK_DIR}: nothing was executed", pytrace=False)
    nb = nbformat.read(path, as_version=4)
    running = {"index": None}

    def on_cell_execute(cell: nbformat.NotebookNode, cell_index: int) -> None:
        running["index"] = cell_index

    client = NotebookClient(
        nb,
        km=AsyncKernelManager(kernel_name=KERNEL_NAME, kernel_spec_manager=kernel_specs),
        kernel_name=KERNEL_NAME,
        timeout=CELL_TIMEOUT,
        resources={"metadata": {"path": str(NOTEBOOK_DIR)}},   # the kernel's working directory
        allow_errors=False,
        force_raise_errors=True,                  # even a "raises-exception" tag fails the test
        skip_cells_with_tag="\x00never-skip",     # honour no "skip-execution" tag
        on_cell_execute=on_cell_execute,
    )
    failure = None
    try:
        client.execute()
    except CellTimeoutError as exc:
        failure = f"{path.name}: cell {running['index']} exceeded {CELL_TIMEOUT} s:\n{exc}"
    except CellExecutionError as exc:
        where = _cell_error(nb)
        idx = where[0] if where else running["index"]
        failure = f"{path.name}: cell {idx} raised:\n{_ANSI.sub('', str(exc))}"
    else:
        where = _cell_error(nb)
        if where is not None:
            failure = f"{path.name}: cell {where[0]} raised:\n{where[1]}"
    if failure:   # outside the except block: the report is the cell's error, not a chained traceback
        pytest.fail(failure, pytrace=False)
    not_run = [i for i, c in enumerate(nb.cells)
               if c.cell_type == "code" and c.source.strip() and c.get("execution_count") is None]
    assert not not_run, f"{path.name}: code cells {not_run} were not executed"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebooks_are_stored_executed(path: Path) -> None:
    # a reader opening a notebook before running it sees its outputs (tools/execute_notebooks.py)
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code" and c.source.strip()]
    assert code and all(c.get("execution_count") for c in code), f"{path.name}: run tools/execute_notebooks.py"
    assert _cell_error(nb) is None
