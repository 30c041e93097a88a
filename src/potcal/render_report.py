"""Execute the report notebook with papermill and convert it to a self-contained HTML file.

python -m potcal.render_report --notebook NB --executed OUT.ipynb --html OUT.html --mode paper \
    --results-dir results --paper-dir data/raw/paper
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

from .io import atomic_path


def without_remote_scripts(html: str) -> str:
    """The HTML without the scripts nbconvert's template loads from a CDN (require.js, MathJax): the report
    uses neither, and offline (a cluster node, a train) they only fail and leave console errors."""
    html = re.sub(r'<script[^>]*\bsrc="https?://[^"]*"[^>]*>\s*</script>', "", html)
    return re.sub(r'<script type="text/x-mathjax-config">.*?</script>', "", html, flags=re.S)


def render(notebook, executed, html, parameters: dict, cwd=None):
    import nbformat
    import papermill as pm
    from nbconvert import HTMLExporter

    Path(executed).parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(executed) as tmp_nb:
        pm.execute_notebook(str(notebook), str(tmp_nb), parameters=parameters, cwd=cwd, progress_bar=False,
                            kernel_name="python3")
    nb = nbformat.read(str(executed), as_version=4)
    exporter = HTMLExporter(exclude_input=True, exclude_input_prompt=True, exclude_output_prompt=True)
    body, _ = exporter.from_notebook_node(nb)
    body = without_remote_scripts(body)
    with atomic_path(html) as tmp:
        Path(tmp).write_text(body)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--notebook", required=True)
    ap.add_argument("--executed", required=True)
    ap.add_argument("--html", required=True)
    ap.add_argument("--mode", required=True)
    ap.add_argument("--results-dir", required=True)
    ap.add_argument("--paper-dir", required=True)
    a = ap.parse_args(argv)
    params = {"mode": a.mode, "results_dir": os.path.abspath(a.results_dir), "paper_dir": os.path.abspath(a.paper_dir)}
    render(a.notebook, a.executed, a.html, params, cwd=os.getcwd())


if __name__ == "__main__":
    main()
