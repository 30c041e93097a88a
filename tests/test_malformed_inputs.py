"""Property-based tests (hypothesis) of the three readers a user feeds by hand: the measurement sheets,
the configuration and the engine's scenario files (issue 14).  For arbitrary malformed input the result is
a valid parse or one clear error naming the place; never a traceback, and never a silently wrong value:
what is accepted obeys every bound the reader declares."""
import copy
import math
import os

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from dem.errors import ScenarioError
from dem.scenario import parse_scenario
from dem.yaml12 import load_yaml
from potcal.config import check_config, coerce_command_line_strings
from potcal.errors import InputError
from potcal.sheets import SHEETS, read_sheet
from support import ROOT

# The default run is derandomized (the same 150 examples every time: nothing passes or fails by chance);
# POTCAL_HYPOTHESIS=deep searches 5000 fresh random examples per test.
settings.register_profile("ci", max_examples=150, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.function_scoped_fixture])
settings.register_profile("deep", max_examples=5000, deadline=None,
                          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
FAST = settings(settings.get_profile(os.environ.get("POTCAL_HYPOTHESIS", "ci")))

# ----------------------------------------------------------------------------- sheets
CELLS = st.one_of(
    st.sampled_from(["", " ", "0", "-1", "1e308", "nan", "inf", "-0", "350", "350.0", "0.5", "pot", "seedling",
                     "pot-pot", "pot-steel", "P01", "1,5", '"', "a\"b", "\t", "12abc", "1e-320", "99.999"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10 ** 6, 10 ** 6).map(str),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=8),
)


@st.composite
def sheet_text(draw, sheet):
    names = [c.name for c in sheet.columns] + [c.name for c in sheet.optional]
    header = draw(st.lists(st.one_of(st.sampled_from(names), st.text(max_size=6)), min_size=0, max_size=9))
    if draw(st.booleans()):
        header = names[:len(sheet.columns)] + header[:2]          # often a nearly valid header
    rows = draw(st.lists(st.lists(CELLS, min_size=0, max_size=len(header) + 2), max_size=6))
    sep = draw(st.sampled_from([",", ",", ",", ";", "\t"]))
    lines = [sep.join(header)] + [sep.join(r) for r in rows]
    return draw(st.sampled_from(["\n", "\r\n", "\n\n"])).join(lines) + draw(st.sampled_from(["", "\n"]))


def _obeys_bounds(df, sheet):
    for col in sheet.columns + tuple(c for c in sheet.optional if c.name in df.columns):
        v = df[col.name]
        if col.kind in ("float", "int"):
            assert all(math.isfinite(x) for x in v)
            for bound, ok in ((col.min_exclusive, lambda x, b: x > b), (col.max_exclusive, lambda x, b: x < b),
                              (col.min_inclusive, lambda x, b: x >= b), (col.max_inclusive, lambda x, b: x <= b)):
                if bound is not None:
                    assert all(ok(x, bound) for x in v), (col.name, list(v))
        elif col.kind == "choice":
            assert set(v) <= set(col.choices)
        elif col.kind == "id":
            assert all(isinstance(x, str) and x.strip() for x in v)


@pytest.mark.parametrize("name", list(SHEETS))
def test_sheet_reader_parses_or_names_the_place(tmp_path, name):
    sheet = SHEETS[name]
    path = tmp_path / sheet.filename

    @FAST
    @given(sheet_text(sheet), st.sampled_from(["utf-8", "utf-8", "utf-16", "latin-1"]))
    def check(text, encoding):
        try:
            path.write_bytes(text.encode(encoding, errors="replace"))
        except UnicodeEncodeError:
            return
        try:
            df = read_sheet(path, sheet)
        except InputError as exc:
            assert str(path) in str(exc)
            return
        _obeys_bounds(df, sheet)
    check()


# ----------------------------------------------------------------------------- configuration
SCHEMA_FILE = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SCHEMA = yaml.safe_load(SCHEMA_FILE.read_text())
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
JUNK = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10 ** 9, 10 ** 9), st.floats(allow_nan=True),
              st.text(max_size=10), st.sampled_from(["300", "1e3", "[1, 2]", "{a: 1}", "true", "X9", ""])),
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=3)),
    max_leaves=8)


def _paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


CONFIG_PATHS = list(_paths(CONFIG))


def _apply(tree, changes):
    """Set each (path, value) of ``changes`` in ``tree``, skipping a path an earlier change removed."""
    for path, value in changes:
        node = tree
        try:
            for k in path[:-1]:
                node = node[k]
            node[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue


@FAST
@given(st.lists(st.tuples(st.sampled_from(CONFIG_PATHS), JUNK), min_size=1, max_size=3))
def test_config_is_valid_or_refused_with_the_key(changes):
    cfg = copy.deepcopy(CONFIG)
    _apply(cfg, changes)
    try:
        coerce_command_line_strings(cfg, SCHEMA)
        validate(cfg, str(SCHEMA_FILE), set_default=True)      # what the workflow does (common.smk)
        check_config(cfg)
    except WorkflowError as exc:
        assert "instance[" in str(exc) or "On instance" in str(exc)   # the schema's message names the key
        return
    except InputError as exc:
        assert exc.key is not None
        return


# ----------------------------------------------------------------------------- scenario files
BASE_SCENARIO = load_yaml((ROOT / "examples" / "sphere_on_plate.yaml").read_text(), "sphere_on_plate.yaml")
SCENARIO_PATHS = list(_paths(BASE_SCENARIO))


@FAST
@given(st.lists(st.tuples(st.sampled_from(SCENARIO_PATHS), JUNK), min_size=1, max_size=3))
def test_scenario_parses_or_names_the_key(changes):
    data = copy.deepcopy(BASE_SCENARIO)
    _apply(data, changes)
    try:
        sc = parse_scenario(data, source="fuzz.yaml", base_dir=str(ROOT / "examples"))
    except ScenarioError as exc:
        assert "fuzz.yaml" in str(exc)
        return
    assert sc.time_step is None or sc.time_step > 0


@FAST
@given(st.text(max_size=200))
def test_scenario_yaml_text_reads_or_names_the_file(text):
    try:
        data = load_yaml(text, "fuzz.yaml")
    except ScenarioError as exc:
        assert "fuzz.yaml" in str(exc)
        return
    try:
        parse_scenario(data, source="fuzz.yaml")
    except ScenarioError as exc:
        assert "fuzz.yaml" in str(exc)
