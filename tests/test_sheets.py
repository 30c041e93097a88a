"""Bad input in a measurement sheet gives one message naming the file, the line and the column."""

import shutil
from pathlib import Path

import pytest

from potcal.errors import InputError
from potcal.sheets import read_raw_dir, read_sheet

from support import RAW


@pytest.fixture
def raw(tmp_path):
    d = tmp_path / "raw"
    shutil.copytree(RAW, d, ignore=shutil.ignore_patterns("paper", "README.md"))
    return d


def edit(path, line_no, column, value):
    """Set one cell (line_no counts the header as line 1)."""
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[line_no - 1].split(",")
    cells[header.index(column)] = value
    lines[line_no - 1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


def test_shipped_sheets_read_cleanly():
    sheets = read_raw_dir(RAW)
    assert set(sheets) == {"pots", "bounce", "tilt", "impacts"}
    assert len(sheets["impacts"]) == 40
    assert {"pot_id", "water_content_pct", "order"} <= set(sheets["impacts"].columns)


@pytest.mark.parametrize(
    "sheet, line, column, value, expected",
    [
        ("bounce.csv", 3, "drop_height_mm", "abc", "expected a number > 0"),
        ("bounce.csv", 4, "drop_height_mm", "0", "expected a number > 0"),
        ("bounce.csv", 5, "drop_height_mm", "-350", "expected a number > 0"),
        ("bounce.csv", 2, "rebound_height_mm", "400", "not above the drop height"),
        ("bounce.csv", 6, "pair", "pot-glass", "one of 'pot-steel', 'pot-pot'"),
        ("pots.csv", 3, "wet_mass_g", "0", "expected a number > 0"),
        ("pots.csv", 4, "dry_mass_g", "-1", "expected a number > 0"),
        ("pots.csv", 5, "dry_mass_g", "99", "not above the wet mass"),
        ("pots.csv", 2, "height_mm", "", "expected a number > 0"),
        ("tilt.csv", 3, "angle_deg", "90", "< 90"),
        ("tilt.csv", 4, "angle_deg", "0", "> 0"),
        ("tilt.csv", 5, "angle_deg", "95.5", "< 90"),
        ("impacts.csv", 7, "specimen", "apple", "one of 'pot', 'seedling'"),
        ("impacts.csv", 8, "mean_pressure_kPa", "1,2", "expected a number"),
        ("impacts.csv", 9, "contact_area_mm2", "nan", "expected a number > 0"),
        ("impacts.csv", 10, "drop_height_mm", "-50", "expected a number > 0"),
        ("impacts.csv", 11, "order", "2.5", "an integer"),
        ("bounce.csv", 3, "rebound_height_mm", "-0.1", "expected a number >= 0 (in mm)"),
        ("pots.csv", 3, "bottom_side_mm", "40.5", "not above the top side (40 mm) of the inverted frustum"),
        ("impacts.csv", 4, "water_content_pct", "100", "expected a number >= 0 and < 100 (in %)"),
        ("impacts.csv", 5, "water_content_pct", "-0.01", "expected a number >= 0 and < 100 (in %)"),
    ],
)
def test_bad_cell_names_file_line_column(raw, sheet, line, column, value, expected):
    if value == "1,2":  # a comma inside a cell makes the row ragged: the CSV itself is malformed
        path = raw / sheet
        lines = path.read_text().splitlines()
        lines[line - 1] += ",extra"
        path.write_text("\n".join(lines) + "\n")
        with pytest.raises(InputError) as exc:
            read_raw_dir(raw)
        assert str(path) in str(exc.value)
        return
    edit(raw / sheet, line, column, value)
    with pytest.raises(InputError) as exc:
        read_raw_dir(raw)
    msg = str(exc.value)
    assert str(raw / sheet) in msg
    assert f"line {line}" in msg
    assert f"column '{column}'" in msg
    assert expected in msg


def test_missing_column(raw):
    p = raw / "tilt.csv"
    lines = p.read_text().splitlines()
    lines = [",".join(c for i, c in enumerate(l.split(",")) if i != 2) for l in lines]
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"tilt.csv, line 1, column 'angle_deg': expected the columns"):
        read_sheet(p, "tilt")


def test_empty_file(raw):
    (raw / "pots.csv").write_text("")
    with pytest.raises(InputError, match=r"pots.csv: expected a header row .* got 'an empty file'"):
        read_raw_dir(raw)


def test_header_only(raw):
    p = raw / "bounce.csv"
    p.write_text(p.read_text().splitlines()[0] + "\n")
    with pytest.raises(InputError, match="at least one data row"):
        read_raw_dir(raw)


def test_duplicate_trial(raw):
    p = raw / "tilt.csv"
    lines = p.read_text().splitlines()
    lines.append(lines[1])
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=rf"line {len(lines)}, column 'trial': expected each trial to appear once"):
        read_raw_dir(raw)


def test_missing_file(raw):
    (raw / "impacts.csv").unlink()
    with pytest.raises(InputError, match="impacts.csv: expected the impacts sheet"):
        read_raw_dir(raw)


def test_optional_covariates_absent_is_fine(raw):
    p = raw / "impacts.csv"
    lines = p.read_text().splitlines()
    header = lines[0].split(",")
    keep = [i for i, c in enumerate(header) if c not in ("pot_id", "water_content_pct", "order")]
    p.write_text("\n".join(",".join(l.split(",")[i] for i in keep) for l in lines) + "\n")
    df = read_sheet(p, "impacts")
    assert "order" not in df.columns and len(df) == 40


def test_sheet_writers_take_the_columns_from_one_home():
    """sheets.sheet_frame orders a writer's columns as the sheet declares them and refuses a column the
    sheet does not have or a missing required one; the reconstruction's decimals name real columns."""
    from potcal.reconstruct import DECIMALS
    from potcal.sheets import SHEETS, sheet_frame
    df = sheet_frame("tilt", {"angle_deg": [40.0], "pair": ["pot-pot"], "trial": [1]})
    assert list(df.columns) == [c.name for c in SHEETS["tilt"].columns]
    with pytest.raises(ValueError, match=r"tilt.csv: no column angle \(its columns: trial, pair, angle_deg\)"):
        sheet_frame("tilt", {"trial": [1], "pair": ["pot-pot"], "angle": [40.0], "angle_deg": [1.0]})
    with pytest.raises(ValueError, match=r"tilt.csv: column angle_deg missing"):
        sheet_frame("tilt", {"trial": [1], "pair": ["pot-pot"]})
    imp = sheet_frame("impacts", {c.name: [1] for c in reversed(SHEETS["impacts"].columns + SHEETS["impacts"].optional[:1])})
    assert list(imp.columns) == [c.name for c in SHEETS["impacts"].columns] + ["pot_id"]
    for name, decimals in DECIMALS.items():
        names = {c.name for c in SHEETS[name].columns + SHEETS[name].optional}
        assert set(decimals) <= names, name


def test_values_on_the_bounds_are_accepted(raw):
    """The inclusive ends of the sheets' ranges are data, not errors: a pot that does not bounce
    (rebound 0 mm, e = 0), a prism (bottom side = top side), water content 0 % and 99.99 %."""
    edit(raw / "bounce.csv", 2, "rebound_height_mm", "0")
    edit(raw / "bounce.csv", 3, "rebound_height_mm", "350")        # rebound = drop height: e = 1
    edit(raw / "pots.csv", 2, "bottom_side_mm", "40.0")
    edit(raw / "impacts.csv", 2, "water_content_pct", "0")
    edit(raw / "impacts.csv", 3, "water_content_pct", "99.99")
    sheets = read_raw_dir(raw)
    assert sheets["bounce"].rebound_height_mm.iloc[:2].tolist() == [0.0, 350.0]
    assert sheets["pots"].bottom_side_mm.iloc[0] == sheets["pots"].top_side_mm.iloc[0] == 40.0
    assert sheets["impacts"].water_content_pct.iloc[:2].tolist() == [0.0, 99.99]


def _sheet(tmp_path, name, text=None, raw=None):
    p = tmp_path / f"{name}.csv"
    if raw is not None:
        p.write_bytes(raw)
    else:
        p.write_text(text)
    return p


SHIPPED = Path(__file__).resolve().parents[1] / "data" / "raw"


@pytest.mark.parametrize("encode, got", [
    (lambda t: t.encode("utf-16"), "UTF-16 text"),
    (lambda t: t.replace("pot-steel", "pot-steél", 1).encode("latin-1"), "byte 0xe9, not UTF-8"),
])
def test_other_encodings_are_refused_by_name(tmp_path, encode, got):
    """UTF-16 or Latin-1 sheets (what a spreadsheet may save): one message naming the file, not a
    UnicodeDecodeError; a UTF-8 byte-order mark is fine."""
    text = (SHIPPED / "bounce.csv").read_text()
    with pytest.raises(InputError, match=got) as e:
        read_sheet(_sheet(tmp_path, "bounce", raw=encode(text)), "bounce")
    assert "bounce.csv" in str(e.value) and "UTF-8" in str(e.value)
    assert len(read_sheet(_sheet(tmp_path, "bom", raw=text.encode("utf-8-sig")), "bounce")) == len(
        read_sheet(SHIPPED / "bounce.csv", "bounce"))


def test_a_folder_in_place_of_a_sheet(tmp_path):
    (tmp_path / "bounce.csv").mkdir()
    with pytest.raises(InputError, match="expected the bounce sheet to be a file, got 'a folder'"):
        read_sheet(tmp_path / "bounce.csv", "bounce")


def test_a_repeated_column_is_refused(tmp_path):
    lines = (SHIPPED / "bounce.csv").read_text().splitlines()
    text = "\n".join([lines[0] + ",rebound_height_mm"] + [ln + ",1.0" for ln in lines[1:]]) + "\n"
    with pytest.raises(InputError, match=r"line 1, column 'rebound_height_mm': expected each column once"):
        read_sheet(_sheet(tmp_path, "bounce", text), "bounce")


@pytest.mark.parametrize("written, meant", [("shoot_mass", "shoot_mass_g"), ("ordr", "order"),
                                            ("Pot_ID", "pot_id"), ("water_content", "water_content_pct")])
def test_a_misspelt_column_is_refused_with_the_name_meant(tmp_path, written, meant):
    lines = (SHIPPED / "impacts.csv").read_text().splitlines()
    value = "0" if written == "shoot_mass" else "1"
    header = lines[0].split(",")
    if meant in header:                       # rename the shipped column
        text = "\n".join([lines[0].replace(meant, written)] + lines[1:]) + "\n"
    else:
        text = "\n".join([lines[0] + "," + written] + [ln + "," + value for ln in lines[1:]]) + "\n"
    with pytest.raises(InputError, match=f"column '{written}'.*did you mean '{meant}'"):
        read_sheet(_sheet(tmp_path, "impacts", text), "impacts")


def test_an_unrelated_extra_column_is_kept(tmp_path):
    lines = (SHIPPED / "impacts.csv").read_text().splitlines()
    text = "\n".join([lines[0] + ",operator_notes"] + [ln + ",ok" for ln in lines[1:]]) + "\n"
    df = read_sheet(_sheet(tmp_path, "impacts", text), "impacts")
    assert (df["operator_notes"] == "ok").all()


def test_one_height_written_two_ways_is_refused(tmp_path):
    """350 and 350.0000001 mm would be two drop heights of one trial each: refused, naming the cell."""
    text = (SHIPPED / "impacts.csv").read_text()
    first = next(i for i, ln in enumerate(text.splitlines()) if ",350," in ln)
    lines = text.splitlines()
    lines[first] = lines[first].replace(",350,", ",350.0000001,", 1)
    with pytest.raises(InputError, match=rf"line {first + 1} .*column 'drop_height_mm': expected one value per drop "
                                         r"height \(this one is within 0.01 mm of 350 mm\)"):
        read_sheet(_sheet(tmp_path, "impacts", "\n".join(lines) + "\n"), "impacts")


@pytest.mark.parametrize("sheet, pair", [("bounce", "pot-pot"), ("bounce", "pot-steel"), ("tilt", "pot-steel")])
def test_a_missing_pair_is_refused_when_the_folder_is_read(tmp_path, sheet, pair):
    """No pot-pot rebound trials used to pass the checks and fail nine jobs later (KeyError 'pot_pot')."""
    import shutil
    raw = tmp_path / "raw"
    shutil.copytree(SHIPPED, raw)
    p = raw / f"{sheet}.csv"
    p.write_text("\n".join(ln for ln in p.read_text().splitlines() if f",{pair}," not in ln) + "\n")
    with pytest.raises(InputError, match=rf"{sheet}.csv, column 'pair': expected trials of each pair .* got 'no {pair} row'"):
        read_raw_dir(raw)
    assert set(read_raw_dir(SHIPPED)) == {"pots", "bounce", "tilt", "impacts"}
