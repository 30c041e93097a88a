"""potcal.io: the project's CSV, JSON and figure writers (issue 38: its mutation run)."""
import json

import numpy as np
import pandas as pd
import pytest

from potcal import io


def test_write_csv_without_the_index_unless_asked(tmp_path):
    df = pd.DataFrame({"a": [1, 2], "b": [0.5, 0.25]}, index=[7, 8])
    io.write_csv(df, tmp_path / "sub" / "t.csv")
    assert (tmp_path / "sub" / "t.csv").read_text() == "a,b\n1,0.5\n2,0.25\n"
    io.write_csv(df, tmp_path / "i.csv", index=True, float_format="%.3f")
    assert (tmp_path / "i.csv").read_text() == ",a,b\n7,1,0.500\n8,2,0.250\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []     # no temporary left


def test_write_json_layout_and_numpy_values(tmp_path):
    obj = {"z": np.float64(0.5), "a": np.int64(3), "ok": np.bool_(True), "v": np.array([1.0, 2.0]),
           "n": [np.int32(1)], "s": "é"}
    io.write_json(obj, tmp_path / "o.json")
    text = (tmp_path / "o.json").read_text()
    assert text == ('{\n  "z": 0.5,\n  "a": 3,\n  "ok": true,\n  "v": [\n    1.0,\n    2.0\n  ],\n  "n": [\n'
                    '    1\n  ],\n  "s": "\\u00e9"\n}\n')
    back = io.read_json(tmp_path / "o.json")
    assert back == {"z": 0.5, "a": 3, "ok": True, "v": [1.0, 2.0], "n": [1], "s": "é"}
    assert type(back["a"]) is int and type(back["ok"]) is bool
    with pytest.raises(TypeError, match="not JSON serialisable: <class 'object'>"):
        io.write_json({"x": object()}, tmp_path / "bad.json")
    assert not (tmp_path / "bad.json").exists()


def test_save_figure_by_its_suffix(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1], [0, 1])
    io.save_figure(fig, tmp_path / "f.png")
    io.save_figure(fig, tmp_path / "f.svg")
    io.save_figure(fig, tmp_path / "g.png", dpi=40, bbox_inches=None)
    io.save_figure(fig, tmp_path / "h.png", bbox_inches=None)
    io.save_figure(fig, tmp_path / "no_suffix")                         # no suffix: a PNG
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "no_suffix").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (tmp_path / "f.svg").read_bytes()[:400]
    from PIL import Image
    # 2 x 1 in at the default 120 dpi, uncut; at 40 dpi; by default fitted to the drawing (tight)
    assert Image.open(tmp_path / "h.png").size == (240, 120)
    assert Image.open(tmp_path / "g.png").size == (80, 40)
    assert Image.open(tmp_path / "f.png").size != (240, 120)
    plt.close(fig)
