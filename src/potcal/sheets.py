"""The raw measurement sheets: their columns, and reading them with errors that point at the cell.

Each sheet is one row per trial. Units are the laboratory's (mm, g, kPa, mm^2, degrees) and are
converted to SI once, in :mod:`potcal.properties`.
"""

from __future__ import annotations

import csv
import difflib
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from .errors import InputError


@dataclass(frozen=True)
class Column:
    name: str
    kind: str  # "id", "float", "int", "choice"
    description: str
    unit: str = "-"
    choices: tuple = ()
    min_exclusive: float | None = None
    max_exclusive: float | None = None
    min_inclusive: float | None = None
    max_inclusive: float | None = None

    def expectation(self) -> str:
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "id":
            return "a non-empty identifier"
        base = "an integer" if self.kind == "int" else "a number"
        bounds = []
        if self.min_exclusive is not None:
            bounds.append(f"> {self.min_exclusive:g}")
        if self.min_inclusive is not None:
            bounds.append(f">= {self.min_inclusive:g}")
        if self.max_exclusive is not None:
            bounds.append(f"< {self.max_exclusive:g}")
        if self.max_inclusive is not None:
            bounds.append(f"<= {self.max_inclusive:g}")
        if bounds:
            base += " " + " and ".join(bounds)
        if self.unit not in ("-", ""):
            base += f" (in {self.unit})"
        return base


@dataclass(frozen=True)
class Sheet:
    name: str
    filename: str
    description: str
    columns: tuple
    optional: tuple = ()
    row_label_column: str = "trial"
    checks: tuple = field(default_factory=tuple)  # callables (df, path) -> None, raising InputError

    def __post_init__(self):
        if self.row_label_column not in [c.name for c in self.columns]:
            raise ValueError(f"sheet {self.filename}: its row label column {self.row_label_column!r} must be one "
                             "of its required columns")


def _positive(name, unit, description):
    return Column(name, "float", description, unit, min_exclusive=0.0)


def _check_rebound_below_drop(df, path):
    bad = df["rebound_height_mm"] > df["drop_height_mm"]
    _raise_first(df, path, bad, "rebound_height_mm",
                 lambda r: f"a rebound height not above the drop height ({r['drop_height_mm']:g} mm)",
                 lambda r: r["rebound_height_mm"])


def _check_dry_below_wet(df, path):
    bad = df["dry_mass_g"] > df["wet_mass_g"]
    _raise_first(df, path, bad, "dry_mass_g",
                 lambda r: f"a dry mass not above the wet mass ({r['wet_mass_g']:g} g)",
                 lambda r: r["dry_mass_g"])


def _check_frustum(df, path):
    bad = df["bottom_side_mm"] > df["top_side_mm"]
    _raise_first(df, path, bad, "bottom_side_mm",
                 lambda r: f"a bottom side not above the top side ({r['top_side_mm']:g} mm) of the inverted frustum",
                 lambda r: r["bottom_side_mm"])


def _check_shoot_mass(df, path):
    """Optional ``shoot_mass_g``: every seedling trial gives its shoot's mass (> 0 g); a pot trial is the
    pot alone and gives 0.  Negative values are refused by the column's own bound."""
    if "shoot_mass_g" not in df.columns:
        return
    seedling = df["specimen"] == "seedling"
    bad = (seedling & ~(df["shoot_mass_g"] > 0)) | (~seedling & (df["shoot_mass_g"] != 0))
    _raise_first(df, path, bad, "shoot_mass_g",
                 lambda r: ("a shoot mass > 0 (in g) on a seedling row" if r["specimen"] == "seedling"
                            else "0 on a pot row (a pot trial is the pot alone: it has no shoot)"),
                 lambda r: r["shoot_mass_g"])


def _raise_first(df, path, mask, column, expected, got):
    if mask.any():
        i = int(mask.to_numpy().nonzero()[0][0])
        r = df.iloc[i]
        value = got(r)
        value = value.item() if hasattr(value, "item") else value   # 350.5, not np.float64(350.5)
        raise InputError(path, expected(r), line=int(df["_line"].iloc[i]), column=column, got=value,
                         row_label=_label(df, i))


def _label(df, i):
    """'trial 3': the row's label, for the checks of a sheet read_sheet has read (its label column is one of
    the sheet's required columns, so it is there)."""
    lab = df.attrs["row_label_column"]
    return f"{lab} {df[lab].iloc[i]}"


POTS = Sheet(
    "pots", "pots.csv", "Pot geometry (inverted square frustum) and masses before and after oven drying.",
    (
        Column("pot_id", "id", "pot identifier"),
        _positive("top_side_mm", "mm", "side of the square top face (the wide, open face of the cell)"),
        _positive("bottom_side_mm", "mm", "side of the square bottom face"),
        _positive("height_mm", "mm", "height of the pot"),
        _positive("wet_mass_g", "g", "mass as tested"),
        _positive("dry_mass_g", "g", "mass after oven drying (drying method)"),
    ),
    row_label_column="pot_id",
    checks=(_check_dry_below_wet, _check_frustum),
)

BOUNCE = Sheet(
    "bounce", "bounce.csv", "Free-fall rebound trials filmed by high-speed camera.",
    (
        Column("trial", "id", "trial identifier"),
        Column("pair", "choice", "material pair", choices=("pot-steel", "pot-pot")),
        _positive("drop_height_mm", "mm", "release height h1 of the pot bottom above the surface"),
        Column("rebound_height_mm", "float", "maximum rebound height h2", "mm", min_inclusive=0.0),
    ),
    checks=(_check_rebound_below_drop,),
)

TILT = Sheet(
    "tilt", "tilt.csv", "Inclinometer (tilting plane) trials: the angle at which the pot block starts to slide.",
    (
        Column("trial", "id", "trial identifier"),
        Column("pair", "choice", "material pair", choices=("pot-pot", "pot-steel")),
        Column("angle_deg", "float", "sliding angle phi", "degree", min_exclusive=0.0, max_exclusive=90.0),
    ),
)

IMPACTS = Sheet(
    "impacts", "impacts.csv", "Drop-impact trials on the steel plate read by the Tekscan pressure sensor.",
    (
        Column("trial", "id", "trial identifier"),
        Column("specimen", "choice", "what was dropped", choices=("pot", "seedling")),
        _positive("drop_height_mm", "mm", "height of the pot bottom above the plate"),
        _positive("mean_pressure_kPa", "kPa", "average contact stress P reported by the I-Scan software"),
        _positive("contact_area_mm2", "mm^2", "contact area A reported by the I-Scan software"),
    ),
    optional=(
        Column("pot_id", "id", "pot identifier (links to pots.csv)"),
        Column("water_content_pct", "float", "water content of the pot (wet basis)", "%",
               min_inclusive=0.0, max_exclusive=100.0),
        Column("order", "int", "sequence in which the trials were run", min_inclusive=1),
        Column("shoot_mass_g", "float", "above-ground mass of a whole seedling (0 on pot rows; a plug "
               "seedling's shoot weighs grams: 1 kg and above is taken for a unit error)", "g",
               min_inclusive=0.0, max_exclusive=1000.0),
    ),
    checks=(_check_shoot_mass,),
)

SHEETS = {s.name: s for s in (POTS, BOUNCE, TILT, IMPACTS)}


def sheet_frame(name: str, data) -> pd.DataFrame:
    """A sheet's table from {column: values} (or a DataFrame), for the programs that write sheets
    (``reconstruct``, ``synthesize``): the sheet's columns in its order, then the optional ones
    given, in theirs.  A required column missing, or a column the sheet does not have, is a
    ValueError naming it: the columns' one home is this module."""
    sheet = SHEETS[name]
    given = list(data.columns) if isinstance(data, pd.DataFrame) else list(data)
    known = [c.name for c in sheet.columns] + [c.name for c in sheet.optional]
    unknown = [c for c in given if c not in known]
    missing = [c.name for c in sheet.columns if c.name not in given]
    if unknown or missing:
        raise ValueError(f"sheet {sheet.filename}: " + "; ".join(
            ([f"no column {', '.join(unknown)} (its columns: {', '.join(known)})"] if unknown else [])
            + ([f"column {', '.join(missing)} missing"] if missing else [])))
    order = [c for c in known if c in given]
    return pd.DataFrame({c: data[c] for c in order})


def read_sheet(path, sheet: Sheet | str) -> pd.DataFrame:
    """Read and validate one sheet. Returns a DataFrame with typed columns and a ``_line`` column.

    Raises :class:`InputError` naming the file, the line and the column for the first problem.
    """
    if isinstance(sheet, str):
        sheet = SHEETS[sheet]
    path = Path(path)
    if not path.exists():
        raise InputError(path, f"the {sheet.name} sheet ({sheet.filename}) to exist")
    if not path.is_file():
        raise InputError(path, f"the {sheet.name} sheet to be a file",
                         got="a folder" if path.is_dir() else "not a file")
    text = _decode(path)
    if not text.strip():
        raise InputError(path, "a header row with the columns " + ", ".join(c.name for c in sheet.columns),
                         got="an empty file")
    header_line, header, rows = _rows(path, text)
    raw = pd.DataFrame([cells for _, cells in rows], columns=header, dtype=object)
    _check_column_names(path, sheet, header, header_line)
    missing = [c.name for c in sheet.columns if c.name not in raw.columns]
    if missing:
        raise InputError(path, "the columns " + ", ".join(c.name for c in sheet.columns),
                         line=header_line, column=missing[0],
                         got="no such column (header: " + ", ".join(raw.columns) + ")")
    if len(raw) == 0:
        raise InputError(path, "at least one data row below the header", got="a header only")
    out = pd.DataFrame(index=raw.index)
    out["_line"] = [line for line, _ in rows]   # the file's own line numbers (blank lines counted)
    out.attrs["row_label_column"] = sheet.row_label_column
    present = list(sheet.columns) + [c for c in sheet.optional if c.name in raw.columns]
    for col in present:   # the row-label column is a required one: it is there
        out[col.name] = _parse_column(path, raw[col.name], col, raw[sheet.row_label_column],
                                      sheet.row_label_column, out["_line"])
    for extra in raw.columns:
        if extra not in out.columns:
            out[extra] = raw[extra]
    idcol = sheet.row_label_column
    dup = out[idcol].duplicated()
    if dup.any():
        i = int(dup.to_numpy().nonzero()[0][0])
        raise InputError(path, f"each {idcol} to appear once", line=int(out["_line"].iloc[i]), column=idcol,
                         got=out[idcol].iloc[i])
    for check in sheet.checks + (_check_heights_distinct,):
        check(out, path)
    return out


def _decode(path) -> str:
    """The file's text as UTF-8 (a byte-order mark allowed); UTF-16 or another 8-bit encoding is refused
    with the byte where it fails, so no sheet is read with misplaced characters."""
    data = path.read_bytes()
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise InputError(path, "a UTF-8 text file (save the sheet as 'CSV UTF-8')", got="UTF-16 text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise InputError(path, "a UTF-8 text file (save the sheet as 'CSV UTF-8')", line=line,
                         got=f"byte 0x{data[exc.start]:02x}, not UTF-8 (Latin-1 or another encoding?)") from None


def _rows(path, text) -> tuple[int, list[str], list[tuple[int, list[str]]]]:
    """The header's line and column names, as written, and each data row as (its first line in the file,
    its cells), read in one pass by the csv module (strict: an unclosed quote is refused, not read to the
    end of the file).  Blank lines are skipped but counted, so every line number is the editor's.  Every
    row must have as many cells as the header (a shorter row would be filled with blanks, a longer one
    lose its last cells)."""
    reader = csv.reader(io.StringIO(text), skipinitialspace=True, strict=True)
    names, header_line, rows = None, None, []
    end = 0   # the line the previous row ended on (a quoted cell may span lines)
    try:
        for row in reader:
            first, end = end + 1, reader.line_num
            if not any(c.strip() for c in row):
                continue
            if names is None:
                names, header_line = [c.strip() for c in row], first
            elif len(row) != len(names):
                raise InputError(path, f"{len(names)} cells, one per column of the header", line=first,
                                 got=f"{len(row)} cells")
            else:
                rows.append((first, row))
    except csv.Error as exc:
        raise InputError(path, "a comma-separated table", line=reader.line_num, got=str(exc)) from None
    if names is None:
        raise InputError(path, "a header row", got="blank rows only")
    seen = set()
    for name in names:
        if name in seen:
            raise InputError(path, "each column once in the header", line=header_line, column=name,
                             got="a repeated column")
        seen.add(name)
    return header_line, names, rows


def _check_column_names(path, sheet: Sheet, header, header_line):
    """A column that is not the sheet's but close to one of its names is a misspelling, refused: otherwise
    an optional column (``shoot_mass_g``) written ``shoot_mass`` would be ignored without a word.  Other
    extra columns (notes) are kept and not used."""
    known = [c.name for c in sheet.columns] + [c.name for c in sheet.optional]
    for name in header:
        if name in known:
            continue
        lower = {k.lower(): k for k in known}
        near = [lower[m] for m in difflib.get_close_matches(name.lower(), list(lower), n=1, cutoff=0.8)]
        if near:
            raise InputError(path, f"the columns of {sheet.filename}: " + ", ".join(known), line=header_line,
                             column=name,
                             got=f"an unknown column (did you mean '{near[0]}'?)")


def _check_heights_distinct(df, path):
    """Drop heights that differ by less than 0.01 mm are one height written two ways (350 and 350.0000001
    would be grouped as two heights): refused, naming the second."""
    if "drop_height_mm" not in df.columns:
        return
    heights = sorted(set(float(h) for h in df["drop_height_mm"]))
    for a, b in zip(heights, heights[1:]):
        if b - a < 0.01:
            i = int((df["drop_height_mm"] == b).to_numpy().nonzero()[0][0])
            raise InputError(path, f"one value per drop height (this one is within 0.01 mm of {a:g} mm)",
                             line=int(df["_line"].iloc[i]), column="drop_height_mm", got=repr(b),
                             row_label=_label(df, i))


def _parse_column(path, series, col: Column, labels, label_name, lines):
    values = []
    for i, (cell, line) in enumerate(zip(series.tolist(), lines.tolist())):
        cell = cell.strip()
        lab = f"{label_name} {labels.iloc[i]}" if col.name != label_name else None
        if col.kind == "id":
            if cell == "":
                raise InputError(path, col.expectation(), line=line, column=col.name, got=cell, row_label=lab)
            values.append(cell)
            continue
        if col.kind == "choice":
            if cell not in col.choices:
                raise InputError(path, col.expectation(), line=line, column=col.name, got=cell, row_label=lab)
            values.append(cell)
            continue
        try:
            v = float(cell)
        except ValueError:
            raise InputError(path, col.expectation(), line=line, column=col.name, got=cell, row_label=lab) from None
        if not math.isfinite(v):
            raise InputError(path, col.expectation(), line=line, column=col.name, got=cell, row_label=lab)
        if col.kind == "int":
            if v != int(v):
                raise InputError(path, col.expectation(), line=line, column=col.name, got=cell, row_label=lab)
            v = int(v)
        if ((col.min_exclusive is not None and not v > col.min_exclusive)
                or (col.min_inclusive is not None and not v >= col.min_inclusive)
                or (col.max_exclusive is not None and not v < col.max_exclusive)
                or (col.max_inclusive is not None and not v <= col.max_inclusive)):
            raise InputError(path, col.expectation(), line=line, column=col.name, got=v, row_label=lab)
        values.append(v)
    if col.kind == "int":
        return pd.Series(values, index=series.index, dtype="int64")
    if col.kind == "float":
        return pd.Series(values, index=series.index, dtype="float64")
    return pd.Series(values, index=series.index, dtype=object)


# the material pairs the bulk properties need from each sheet (restitution and static friction of both)
REQUIRED_PAIRS = {"bounce": ("pot-steel", "pot-pot"), "tilt": ("pot-pot", "pot-steel")}


def read_raw_dir(raw_dir) -> dict[str, pd.DataFrame]:
    """Read and validate all four sheets of a measurement folder, and that bounce.csv and tilt.csv hold
    trials of every pair the properties need (else the workflow would fail jobs later)."""
    raw_dir = Path(raw_dir)
    sheets = {name: read_sheet(raw_dir / s.filename, s) for name, s in SHEETS.items()}
    for name, pairs in REQUIRED_PAIRS.items():
        absent = [p for p in pairs if not (sheets[name]["pair"] == p).any()]
        if absent:
            raise InputError(raw_dir / SHEETS[name].filename, "trials of each pair " + ", ".join(pairs),
                             column="pair", got=f"no {absent[0]} row")
    return sheets
