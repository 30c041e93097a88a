"""Bad input in a measurement sheet gives one message naming the file, the line and the column."""

import csv
import io
import os
import shutil
from pathlib import Path

import pandas as pd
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
    p = _sheet(tmp_path, "impacts", "\n".join(lines) + "\n")
    trial = lines[first].split(",")[0]
    assert _message(p, "impacts") == (f"{p}, line {first + 1} (trial {trial}), column 'drop_height_mm': expected one "
                                      "value per drop height (this one is within 0.01 mm of 350 mm), got "
                                      "'350.0000001'")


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


# --- every refusal, its whole message (issue 17: the tests above check a fragment; a message that loses
# its line, its row label, the value found or a word of what was expected must fail a test) ---------------

def _message(path, sheet):
    with pytest.raises(InputError) as e:
        read_sheet(path, sheet)
    return str(e.value)


def _with_line(tmp_path, name, line_no, new_line, append=False):
    """The shipped sheet `name` with line `line_no` (the header is line 1) replaced, or a line appended."""
    lines = (SHIPPED / f"{name}.csv").read_text().splitlines()
    if append:
        lines.append(new_line)
    else:
        lines[line_no - 1] = new_line
    return _sheet(tmp_path, name, "\n".join(lines) + "\n")


IMPACT_COLUMNS = ("trial, specimen, drop_height_mm, mean_pressure_kPa, contact_area_mm2, pot_id, "
                  "water_content_pct, order, shoot_mass_g")


@pytest.mark.parametrize("name, line_no, new_line, expected", [
    # a cell the column's kind or bounds refuse, with the row's label and the cell as written
    ("bounce", 3, "2,pot-glass,350,18.0",
     "line 3 (trial 2), column 'pair': expected one of 'pot-steel', 'pot-pot', got 'pot-glass'"),
    ("bounce", 4, "3,pot-steel,abc,14.0",
     "line 4 (trial 3), column 'drop_height_mm': expected a number > 0 (in mm), got 'abc'"),
    ("bounce", 4, "3,pot-steel,inf,14.0",
     "line 4 (trial 3), column 'drop_height_mm': expected a number > 0 (in mm), got 'inf'"),
    ("bounce", 4, "3,pot-steel,0,14.0",
     "line 4 (trial 3), column 'drop_height_mm': expected a number > 0 (in mm), got 0.0"),
    ("bounce", 2, ",pot-steel,350,13.8", "line 2, column 'trial': expected a non-empty identifier, got ''"),
    ("pots", 3, "P02,40.0,20.0,45.0,15.04,",
     "line 3 (pot_id P02), column 'dry_mass_g': expected a number > 0 (in g), got ''"),
    ("tilt", 2, "1,pot-pot,90", "line 2 (trial 1), column 'angle_deg': "
                                "expected a number > 0 and < 90 (in degree), got 90.0"),
    ("impacts", 2, "1,seedling,50,15.70,281.25,P07,100,28", "line 2 (trial 1), column 'water_content_pct': "
                                                           "expected a number >= 0 and < 100 (in %), got 100.0"),
    ("impacts", 3, "2,seedling,50,18.09,250.00,P06,59.13,2.5",
     "line 3 (trial 2), column 'order': expected an integer >= 1, got '2.5'"),
    ("impacts", 3, "2,seedling,50,18.09,250.00,P06,59.13,0",
     "line 3 (trial 2), column 'order': expected an integer >= 1, got 0"),
    ("impacts", 2, "1,seedling,50,15.70,281.25,,59.72,28",
     "line 2 (trial 1), column 'pot_id': expected a non-empty identifier, got ''"),
    # the cross-column checks, with the value found and the row's label
    ("bounce", 5, "4,pot-steel,350,350.5", "line 5 (trial 4), column 'rebound_height_mm': "
                                           "expected a rebound height not above the drop height (350 mm), got 350.5"),
    ("pots", 4, "P03,40.0,20.0,45.0,15.43,15.5",
     "line 4 (pot_id P03), column 'dry_mass_g': expected a dry mass not above the wet mass (15.43 g), got 15.5"),
    ("pots", 2, "P01,40.0,41.0,45.0,15.86,6.39", "line 2 (pot_id P01), column 'bottom_side_mm': expected a bottom "
                                                 "side not above the top side (40 mm) of the inverted frustum, got 41.0"),
    ("tilt", 3, "1,pot-pot,38.39", "line 3, column 'trial': expected each trial to appear once, got '1'"),
    # the rows' shape and the header
    ("bounce", 3, "2,pot-steel,350,18.0,late", "line 3: expected 4 cells, one per column of the header, got '5 cells'"),
    ("bounce", 1, "trial,pair,drop_height_mm,pair",
     "line 1, column 'pair': expected each column once in the header, got 'a repeated column'"),
    ("tilt", 1, "trial,pair,angle",
     "line 1, column 'angle_deg': expected the columns trial, pair, angle_deg, got "
     "'no such column (header: trial, pair, angle)'"),
    ("impacts", 1, "trial,specimen,drop_height_mm,mean_pressure_kPa,contact_area_mm2,pot_id,water_content_pct,ordr",
     "line 1, column 'ordr': expected the columns of impacts.csv: " + IMPACT_COLUMNS
     + ", got \"an unknown column (did you mean 'order'?)\""),
])
def test_each_refusal_in_full(tmp_path, name, line_no, new_line, expected):
    path = _with_line(tmp_path, name, line_no, new_line)
    assert _message(path, name) == f"{path}, {expected}"


def test_each_refusal_of_the_file_in_full(tmp_path):
    """What is wrong with the file as a whole: its encoding (on the line of the first bad byte), emptiness, a
    header alone, a cell csv cannot read, a path that is not a file, and a sheet without a pair."""
    text = (SHIPPED / "bounce.csv").read_text()
    utf8 = "a UTF-8 text file (save the sheet as 'CSV UTF-8')"
    for bom in ("utf-16-le", "utf-16-be"):
        p = _sheet(tmp_path, "bounce", raw=("\ufeff" + text).encode(bom))
        assert _message(p, "bounce") == f"{p}: expected {utf8}, got 'UTF-16 text'"
    lines = text.splitlines()
    lines[4] = lines[4].replace("pot-steel", "pot-steél")
    p = _sheet(tmp_path, "bounce", raw="\n".join(lines).encode("latin-1"))
    assert _message(p, "bounce") == f"{p}, line 5: expected {utf8}, got 'byte 0xe9, not UTF-8 (Latin-1 or another encoding?)'"
    p = _sheet(tmp_path, "bounce", "\n\n")
    assert _message(p, "bounce") == (f"{p}: expected a header row with the columns trial, pair, drop_height_mm, "
                                     "rebound_height_mm, got 'an empty file'")
    p = _sheet(tmp_path, "bounce", ",,,\n , ,,\n")
    assert _message(p, "bounce") == f"{p}: expected a header row, got 'blank rows only'"
    p = _sheet(tmp_path, "bounce", lines[0] + "\n")
    assert _message(p, "bounce") == f"{p}: expected at least one data row below the header, got 'a header only'"
    huge = "x" * (csv.field_size_limit() + 1)
    p = _sheet(tmp_path, "bounce", "\n".join(lines[:3] + [f"3,pot-steel,350,{huge}"]) + "\n")
    assert _message(p, "bounce") == (f"{p}, line 4: expected a comma-separated table, got "
                                     f"'field larger than field limit ({csv.field_size_limit()})'")
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    assert _message(fifo, "bounce") == f"{fifo}: expected the bounce sheet to be a file, got 'not a file'"
    assert _message(tmp_path / "none.csv", "tilt") == f"{tmp_path / 'none.csv'}: expected the tilt sheet (tilt.csv) to exist"
    raw = tmp_path / "raw"
    shutil.copytree(SHIPPED, raw)
    p = raw / "tilt.csv"
    p.write_text("\n".join(ln for ln in p.read_text().splitlines() if ",pot-pot," not in ln) + "\n")
    with pytest.raises(InputError) as e:
        read_raw_dir(raw)
    assert str(e.value) == f"{p}, column 'pair': expected trials of each pair pot-pot, pot-steel, got 'no pot-pot row'"


def test_blank_lines_and_quoted_cells(tmp_path):
    """A blank line anywhere is skipped (the rows after it are still checked), and a quoted cell with a comma,
    after a space, is one cell (notes), in the row-shape check and in the table alike."""
    lines = (SHIPPED / "tilt.csv").read_text().splitlines()
    text = "\n".join([lines[0] + ",notes", ""] + [ln + ",ok" for ln in lines[1:3]] + [""]
                     + [lines[3] + ', "cracked, wet"'] + [ln + ",ok" for ln in lines[4:]]) + "\n"
    df = read_sheet(_sheet(tmp_path, "tilt", text), "tilt")
    assert df["notes"].tolist()[:4] == ["ok", "ok", "cracked, wet", "ok"]
    ragged = text.replace(', "cracked, wet"', ', "cracked, wet",late')
    p = _sheet(tmp_path, "tilt", ragged)
    assert _message(p, "tilt") == f"{p}, line 6: expected 4 cells, one per column of the header, got '5 cells'"


def test_the_table_read(tmp_path):
    """The typed table: lines counted from the header as 1, each column in its kind's dtype with the
    file's values, extra columns kept as written, the rows in the file's order."""
    df = read_sheet(SHIPPED / "impacts.csv", "impacts")
    rows = list(csv.reader(io.StringIO((SHIPPED / "impacts.csv").read_text())))
    assert df["_line"].tolist() == list(range(2, len(rows) + 1))
    assert df.index.tolist() == list(range(len(rows) - 1))
    assert df["order"].dtype == "int64" and df["order"].tolist() == [int(r[7]) for r in rows[1:]]
    assert df["drop_height_mm"].dtype == "float64"
    assert df["mean_pressure_kPa"].tolist() == [float(r[3]) for r in rows[1:]]
    assert df["specimen"].dtype == object and df["specimen"].tolist() == [r[1] for r in rows[1:]]
    assert df["pot_id"].tolist() == [r[5] for r in rows[1:]]


def test_the_shoot_mass_checks(tmp_path):
    """shoot_mass_g: > 0 on each seedling row, exactly 0 on each pot row, each refusal naming its row."""
    lines = (SHIPPED / "impacts.csv").read_text().splitlines()
    specimen = [ln.split(",")[1] for ln in lines[1:]]
    good = [ln + "," + ("3.5" if s == "seedling" else "0") for ln, s in zip(lines[1:], specimen)]
    df = read_sheet(_sheet(tmp_path, "impacts", "\n".join([lines[0] + ",shoot_mass_g"] + good) + "\n"), "impacts")
    assert df["shoot_mass_g"].tolist() == [3.5 if s == "seedling" else 0.0 for s in specimen]
    seed, pot = specimen.index("seedling"), specimen.index("pot")
    for row, value, expected in [
        (seed, "0", "a shoot mass > 0 (in g) on a seedling row"),
        (seed, "0.5", None),
        (pot, "1", "0 on a pot row (a pot trial is the pot alone: it has no shoot)"),
        (pot, "0.5", "0 on a pot row (a pot trial is the pot alone: it has no shoot)"),
    ]:
        bad = list(good)
        bad[row] = lines[row + 1] + "," + value
        p = _sheet(tmp_path, "impacts", "\n".join([lines[0] + ",shoot_mass_g"] + bad) + "\n")
        if expected is None:
            assert read_sheet(p, "impacts")["shoot_mass_g"].iloc[row] == 0.5
            continue
        trial = lines[row + 1].split(",")[0]
        assert _message(p, "impacts") == (f"{p}, line {row + 2} (trial {trial}), column 'shoot_mass_g': "
                                          f"expected {expected}, got {float(value)!r}")


def test_the_ranges_at_their_ends(tmp_path):
    """A dry mass equal to the wet mass (nothing to dry), heights 0.01 mm apart (two heights; closer is
    one written two ways) and 1 mm apart; a sheet of one's own with an upper inclusive bound and no unit."""
    edited = _with_line(tmp_path, "pots", 2, "P01,40.0,20.0,45.0,15.86,15.86")
    assert read_sheet(edited, "pots")["dry_mass_g"].iloc[0] == 15.86
    lines = (SHIPPED / "bounce.csv").read_text().splitlines()
    for low, high in (("0.01", "0.02"), ("350", "351")):
        rows = [lines[0], f"1,pot-steel,{low},0", f"2,pot-steel,{high},0"]
        df = read_sheet(_sheet(tmp_path, "bounce", "\n".join(rows) + "\n"), "bounce")
        assert df["drop_height_mm"].tolist() == [float(low), float(high)]
    from potcal.sheets import Column, Sheet
    own = Sheet("own", "own.csv", "a sheet of one's own", (
        Column("trial", "id", "trial"),
        Column("share", "float", "a fraction", "", min_inclusive=0.0, max_inclusive=1.0),
        Column("count", "int", "a count", "-", max_exclusive=10)))
    assert read_sheet(_sheet(tmp_path, "own", "trial,share,count\na,0,9\nb,1,0\n"), own)["share"].tolist() == [0.0, 1.0]
    p = _sheet(tmp_path, "own", "trial,share,count\na,1.5,1\n")
    assert _message(p, own) == f"{p}, line 2 (trial a), column 'share': expected a number >= 0 and <= 1, got 1.5"
    p = _sheet(tmp_path, "own", "trial,share,count\na,0.5,10\n")
    assert _message(p, own) == f"{p}, line 2 (trial a), column 'count': expected an integer < 10, got 10"


def test_sheet_frame_messages_in_full():
    from potcal.sheets import sheet_frame
    with pytest.raises(ValueError) as e:
        sheet_frame("bounce", pd.DataFrame({"trial": [1], "height": [1.0], "h2": [0.5]}))
    assert str(e.value) == ("sheet bounce.csv: no column height, h2 (its columns: trial, pair, drop_height_mm, "
                            "rebound_height_mm); column pair, drop_height_mm, rebound_height_mm missing")
    with pytest.raises(ValueError) as e:
        sheet_frame("tilt", {"trial": [1], "pair": ["pot-pot"], "angle_deg": [40.0], "notes": ["x"]})
    assert str(e.value) == "sheet tilt.csv: no column notes (its columns: trial, pair, angle_deg)"
    df = sheet_frame("tilt", pd.DataFrame({"angle_deg": [40.0], "trial": [1], "pair": ["pot-pot"]}))
    assert list(df.columns) == ["trial", "pair", "angle_deg"] and df["angle_deg"].tolist() == [40.0]


@pytest.mark.parametrize("written", ["trials_no", "specimen_type", "drop_mm"])
def test_a_column_only_somewhat_like_a_known_one_is_kept(tmp_path, written):
    """Below difflib's 0.8 likeness (trials_no ~ trial 0.71), a column is a user's own, kept as written."""
    lines = (SHIPPED / "impacts.csv").read_text().splitlines()
    text = "\n".join([lines[0] + "," + written] + [ln + ",  x" for ln in lines[1:]]) + "\n"
    assert (read_sheet(_sheet(tmp_path, "impacts", text), "impacts")[written] == "x").all()


def test_line_numbers_are_the_files_own(tmp_path):
    """Blank lines (before the header or between rows) and a quoted cell over two lines are counted, so a
    refused cell is named on the line an editor shows (it was named one line early after a blank line)."""
    text = ("\ntrial,pair,angle_deg,notes\n1,pot-pot,41.75,\"two\nlines\"\n\n2,pot-pot,95,\n3,pot-steel,30,\n")
    p = _sheet(tmp_path, "tilt", text)
    assert _message(p, "tilt") == (f"{p}, line 6 (trial 2), column 'angle_deg': "
                                   "expected a number > 0 and < 90 (in degree), got 95.0")
    df = read_sheet(_sheet(tmp_path, "tilt", text.replace(",95,", ",38,")), "tilt")
    assert df["_line"].tolist() == [3, 6, 7] and df["notes"].iloc[0] == "two\nlines"
    p = _sheet(tmp_path, "tilt", text.replace("trial,", "trail,"))
    assert _message(p, "tilt") == (f"{p}, line 2, column 'trail': expected the columns of tilt.csv: trial, pair, "
                                   "angle_deg, got \"an unknown column (did you mean 'trial'?)\"")


def test_an_unclosed_quote_is_refused(tmp_path):
    """An unclosed quote would swallow the rest of the file into one cell: refused where the file ends."""
    lines = (SHIPPED / "tilt.csv").read_text().splitlines()
    p = _sheet(tmp_path, "tilt", "\n".join(lines[:3] + ['3,pot-pot,"39.56'] + lines[4:]) + "\n")
    assert _message(p, "tilt") == f"{p}, line {len(lines)}: expected a comma-separated table, got 'unexpected end of data'"


def test_a_sheet_labels_its_rows_by_a_required_column():
    from potcal.sheets import Column, Sheet
    with pytest.raises(ValueError, match="sheet own.csv: its row label column 'trial' must be one of its required"):
        Sheet("own", "own.csv", "no trial column", (Column("share", "float", "a fraction"),))
    with pytest.raises(ValueError, match="row label column 'pot_id'"):
        Sheet("own", "own.csv", "label optional", (Column("trial", "id", "t"),), row_label_column="pot_id",
              optional=(Column("pot_id", "id", "p"),))
