"""The example notebook (examples/d_ig_sweep.ipynb) runs without error, executed with nbclient on the
system Python's kernel, on the small scene (MILLVIZ_EXAMPLE_SMALL), in the scratch folder."""
import os
import pathlib

import nbformat
from nbclient import NotebookClient

EXAMPLE = pathlib.Path(__file__).resolve().parents[2] / "examples" / "d_ig_sweep.ipynb"


def test_example_notebook_runs(scratch):
    nb = nbformat.read(EXAMPLE, as_version=4)
    os.environ["MILLVIZ_EXAMPLE_SMALL"] = "1"
    work = scratch / "notebook"
    (work / "out").mkdir(parents=True)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(work)}}).execute()
    assert (work / "out" / "notebook_d_ig_sweep.png").stat().st_size > 1000
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
