"""potcal.render_report: a tiny notebook executed with its parameters and written as offline HTML (issue 38)."""
import os

import pytest

from potcal import render_report as rr


def test_remote_scripts_and_mathjax_config_are_removed():
    html = ('<head><script src="https://cdn.example/require.js"></script>\n'
            '<script type="text/javascript" src="http://cdn.example/mathjax.js?config=x" async>  </script>'
            '<script type="text/x-mathjax-config">\nMathJax.Hub.Config({});\n</script>'
            '<script src="local.js"></script><script>var a = 1;</script></head>')
    assert rr.without_remote_scripts(html) == '<head>\n<script src="local.js"></script><script>var a = 1;</script></head>'
    assert rr.without_remote_scripts("<p>plain</p>") == "<p>plain</p>"
    two = '<script type="text/x-mathjax-config">a</script><p>x</p><script type="text/x-mathjax-config">b</script>'
    assert rr.without_remote_scripts(two) == "<p>x</p>"                   # not greedy: the text between stays


def test_main_passes_absolute_folders(monkeypatch, tmp_path):
    seen = []
    monkeypatch.setattr(rr, "render", lambda *a, **k: seen.append((a, k)))
    monkeypatch.chdir(tmp_path)
    rr.main(["--notebook", "nb.ipynb", "--executed", "out/x.ipynb", "--html", "out/x.html", "--mode", "paper",
             "--results-dir", "results", "--paper-dir", "data/paper"])
    assert seen == [(("nb.ipynb", "out/x.ipynb", "out/x.html",
                      {"mode": "paper", "results_dir": str(tmp_path / "results"),
                       "paper_dir": str(tmp_path / "data" / "paper")}), {"cwd": os.getcwd()})]
    full = ["--notebook", "nb.ipynb", "--executed", "x.ipynb", "--html", "x.html", "--mode", "paper",
            "--results-dir", "r", "--paper-dir", "p"]
    for k in range(0, len(full), 2):                                 # each option is required
        with pytest.raises(SystemExit):
            rr.main(full[:k] + full[k + 2:])
    assert len(seen) == 1


def test_a_notebook_is_executed_with_its_parameters_and_rendered(tmp_path, capfd):
    import re

    import nbformat
    # a kernel the notebook names that is not installed: the report runs on python3 whatever it names
    nb = nbformat.v4.new_notebook(metadata={"kernelspec": {"name": "no-such-kernel", "language": "python",
                                                           "display_name": "elsewhere"},
                                            "language_info": {"name": "python"}})
    params = nbformat.v4.new_code_cell("mode = 'dem'")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell("import os\nprint(f'mode={mode} cwd={os.path.basename(os.getcwd())}')"),
                nbformat.v4.new_code_cell("1 + 41"), nbformat.v4.new_markdown_cell("# Results")]
    nbformat.write(nb, tmp_path / "nb.ipynb")
    (tmp_path / "work").mkdir()
    out = tmp_path / "out" / "deeper"
    for _ in range(2):                                                 # into folders not made yet, then again
        rr.render(tmp_path / "nb.ipynb", out / "x.ipynb", out / "x.html", {"mode": "paper"}, cwd=str(tmp_path / "work"))
    assert "Executing" not in capfd.readouterr().err                   # no progress bar in the job's log
    executed = nbformat.read(str(out / "x.ipynb"), as_version=4)
    assert executed.cells[2].outputs[0]["text"] == "mode=paper cwd=work\n"
    html = (out / "x.html").read_text()
    assert "42" in html and not re.search(r"\[\d+\]:", html)            # the result without its Out prompt
    assert 'id="Results">Results' in html and 'class="jp-InputPrompt' not in html   # text not indented by a prompt
    assert "mode=paper cwd=work" in html and "print(f" not in html             # the input cells left out
    # no script loaded from a CDN (the template's module script imports mermaid only for mermaid diagrams)
    assert not re.search(r"<script[^>]*\bsrc=\"https?://", html) and "text/x-mathjax-config" not in html
    assert sorted(p.name for p in out.iterdir()) == ["x.html", "x.ipynb"]
