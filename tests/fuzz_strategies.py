"""Hypothesis strategies for the fuzz tests: values for every config field, of the right type
(in range, at and past the bounds, extreme, not finite) and of wrong types, TOML files whole
and mangled, and ``--grid`` specs."""

from __future__ import annotations

import math
import string
from typing import Any

import tomli_w
from hypothesis import strategies as st

from patchsort.config import Config
from tests.fuzz_helpers import Field, toml_value

#: largest values drawn for fields whose allowed maximum makes a 5-step run take tens of
#: seconds (the placement of hundreds of pucks, 64 robots' cameras, a 1280-pixel camera's
#: tables): the fuzz tests look for wrong answers, not for slow ones
COST_CAPS: dict[str, float] = {
    "robots.count": 8, "pucks.per_colour": 20, "camera.width": 320, "camera.height": 240,
    "physics.substeps": 20, "physics.engine_substeps": 8,
}

_WORDS = st.text(alphabet=string.ascii_letters + string.digits + "_", min_size=1, max_size=12)
_ANY_TEXT = st.text(max_size=20)


def _scale(f: Field) -> float:
    """A plausible magnitude for an unbounded field: ten times its default, at least 10."""
    d = f.default if isinstance(f.default, int | float) and not isinstance(f.default, bool) \
        else 1.0
    return max(10.0 * abs(float(d)), 10.0)


def _span(f: Field) -> tuple[float, float]:
    """Low and high ends of the plausible range of a numeric field (bounds, caps, scale)."""
    lo = f.low if f.low is not None else -_scale(f)
    hi = f.high if f.high is not None else (lo if lo > 0 else 0.0) + _scale(f)
    hi = min(hi, COST_CAPS.get(f.dotted, hi))
    return lo, hi


def in_range(f: Field) -> st.SearchStrategy[Any]:
    """Right-typed values the field's bounds allow (capped for cost), bounds included."""
    kind = f.kind
    if kind in ("int", "float"):
        lo, hi = _span(f)
        if kind == "int":
            ilo, ihi = math.ceil(lo), math.floor(hi)
            ilo += 1 if f.low_open and ilo == f.low else 0
            ihi -= 1 if f.high_open and ihi == f.high else 0
            return st.integers(ilo, max(ilo, ihi))
        return st.floats(lo, hi, exclude_min=f.low_open and f.low is not None,
                         exclude_max=f.high_open and f.high is not None, allow_nan=False)
    if kind == "literal":
        return st.sampled_from(f.options)
    if kind == "bool":
        return st.booleans()
    if kind == "float_list":
        return st.lists(st.floats(0.0, 1000.0), min_size=f.min_length or 0,
                        max_size=f.max_length or 40)
    if kind == "str":
        return st.one_of(st.sampled_from(["seeker", "proximal", "wander"]), _WORDS)
    if kind == "str_list":
        return st.lists(_WORDS, min_size=f.min_length or 0, max_size=f.max_length or 8)
    if kind == "pair":
        return st.tuples(st.floats(-200, 200), st.floats(-200, 200))
    if kind == "lab_map":
        names = st.sampled_from(["floor", "wall", "robot", "red", "green", "pink", "blue"])
        lab = st.tuples(st.floats(0, 100), st.floats(-128, 127), st.floats(-128, 127))
        return st.dictionaries(names, lab, min_size=1, max_size=4)
    coord = st.floats(-100, 100)
    if kind == "pucks":
        return st.lists(st.tuples(coord, coord, st.sampled_from(["red", "green", "pink"])),
                        max_size=12)
    return st.lists(st.tuples(coord, coord, st.floats(-360, 360)), max_size=5)


def past_bounds(f: Field) -> st.SearchStrategy[Any]:
    """Values just past a bound, and far past it."""
    out: list[Any] = []
    step = 1 if f.kind == "int" else 1e-9
    if f.low is not None:
        out += [f.low - step, f.low - 1e6] + ([f.low] if f.low_open else [])
    if f.high is not None:
        out += [f.high + step, f.high + 1e6] + ([f.high] if f.high_open else [])
    if f.kind == "int":
        out = [int(v) for v in out]
    return st.sampled_from(out) if out else st.nothing()


def extreme(f: Field) -> st.SearchStrategy[Any]:
    """Allowed by the bounds but of no physical scale: huge and tiny magnitudes."""
    if f.kind not in ("int", "float") or f.dotted in COST_CAPS:
        return st.nothing()
    lo = f.low if f.low is not None else -math.inf
    hi = f.high if f.high is not None else math.inf
    raw = [1e300, -1e300, 1e-300, 2**62, -(2**62), 2**70, 1e15]
    ok = [v for v in raw if lo <= v <= hi and not (v == lo and f.low_open)]
    if f.kind == "int":
        ok = [int(v) for v in ok if float(v).is_integer()]
    return st.sampled_from(ok) if ok else st.nothing()


NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])


def wrong_type(f: Field) -> st.SearchStrategy[Any]:
    """Values of another type than the field's."""
    kind = f.kind
    others: list[st.SearchStrategy[Any]] = [st.dictionaries(_WORDS, st.integers(), max_size=2)]
    if kind != "bool":
        others.append(st.booleans())
    else:
        others.append(st.sampled_from([0, 1, 2.5, "yes"]))
    if kind not in ("str", "literal"):
        others.append(_WORDS)
    if kind not in ("str_list", "float_list", "pucks", "poses", "pair"):
        others.append(st.lists(st.integers(-5, 5), max_size=3))
    else:
        others += [st.integers(-5, 5), st.lists(_WORDS, min_size=1, max_size=3),
                   st.lists(st.lists(st.integers(-5, 5), max_size=4), max_size=3)]
    if kind == "int":
        others.append(st.floats(-10, 10).filter(lambda v: not v.is_integer()))
    if kind in ("str", "literal", "str_list"):
        others += [st.integers(), st.floats(allow_nan=False)]
    return st.one_of(others)


#: text that is not a TOML value, or is one of a surprising type (date, inline table)
JUNK = st.one_of(
    _ANY_TEXT,
    st.sampled_from(["", " ", "[", "]", "{", "\"", "'", "=", "1979-05-27", "07:32:00",
                     "1979-05-27T07:32:00Z", "{a = 1}", "[1, 'a']", "0x10", "0o7", "1_000",
                     "+inf", "-nan", "1e999", "9" * 40, "true false", "\x00", "é", "🦀",
                     "[[1]]", "\"\"\"x\"\"\"", "nan", "-0.0", "1e-400"]),
)


def set_value(f: Field) -> st.SearchStrategy[str]:
    """The text after ``--set FIELD=``: a value of any of the kinds above."""
    ok = in_range(f)  # weighted so that about half the draws run
    literal = st.one_of(ok, ok, ok, past_bounds(f), extreme(f), wrong_type(f),
                        NON_FINITE if f.kind == "float" else st.nothing())
    text = literal.map(toml_value)
    return st.one_of(text, text, text, JUNK)


def config_table(fields: list[Field], data: st.DataObject, n_max: int = 4) -> dict[str, Any]:
    """A config as nested dicts: a few fields set to values of any kind (``set_value``'s
    literals, not its junk text), the rest left to the defaults."""
    chosen = data.draw(st.lists(st.sampled_from(fields), min_size=1, max_size=n_max,
                                unique_by=lambda f: f.dotted))
    table: dict[str, Any] = {}
    for f in chosen:
        ok = in_range(f)
        value = data.draw(st.one_of(ok, ok, ok, past_bounds(f), extreme(f), wrong_type(f)),
                          label=f.dotted)
        node = table
        *sections, leaf = f.dotted.split(".")
        for s in sections:
            node = node.setdefault(s, {})
        node[leaf] = value
    return table


def mangle(text: str, data: st.DataObject) -> str:
    """The text with a few characters deleted, inserted or replaced, or cut short."""
    ops = data.draw(st.lists(st.tuples(st.sampled_from(["del", "ins", "rep", "cut"]),
                                       st.integers(0, max(0, len(text))),
                                       st.sampled_from(list("[]{}=\"'.,#\n x1-\x00é"))),
                             min_size=1, max_size=4))
    for op, i, ch in ops:
        i = min(i, len(text))
        if op == "del":
            text = text[:i] + text[i + 1:]
        elif op == "ins":
            text = text[:i] + ch + text[i:]
        elif op == "rep":
            text = text[:i] + ch + text[i + 1:]
        else:
            text = text[:i]
    return text


def toml_file(fields: list[Field], data: st.DataObject) -> bytes:
    """A config file's bytes: a drawn config, the paper's config mangled, junk text, a
    valid file with an unknown key or section, or bytes that are not UTF-8."""
    kind = data.draw(st.sampled_from(["drawn", "drawn", "drawn", "mangled", "junk", "unknown",
                                      "binary"]))
    if kind == "drawn":
        return tomli_w.dumps(config_table(fields, data)).encode()
    if kind == "mangled":
        return mangle(Config.paper().to_toml(), data).encode()
    if kind == "junk":
        return data.draw(st.text(max_size=200)).encode()
    if kind == "unknown":
        section = data.draw(st.sampled_from(["", "[robots]\n", "[nosuch]\n", "[controller]\n"]))
        key = data.draw(_WORDS)
        return f"{section}{key} = 1\n".encode()
    return data.draw(st.binary(min_size=1, max_size=64)) + b"\xff\xfe"


def grid_spec(fields: list[Field], data: st.DataObject) -> str:
    """A ``--grid`` spec: FIELD=V1,V2 with fields and values of any kind, or mangled."""
    known = st.one_of(st.sampled_from(["robots", "controller"]),
                      st.sampled_from([f.dotted for f in fields]))
    name = data.draw(st.one_of(known, known, known, _ANY_TEXT))
    f = next((x for x in fields if x.dotted == name), None)
    if f is not None and f.kind in ("int", "float", "literal", "str"):
        ok = in_range(f).map(toml_value)
        value = st.one_of(ok, ok, set_value(f))
    elif name == "robots":
        value = st.one_of(st.integers(0, 4).map(str), st.integers(0, 4).map(str), JUNK)
    elif name == "controller":
        value = st.one_of(st.sampled_from(["seeker", "proximal", "wander", "nosuch"]), JUNK)
    else:
        value = JUNK
    values = data.draw(st.lists(value, min_size=0, max_size=2))
    sep = data.draw(st.sampled_from(["=", "=", "=", "=", "", "==", ":"]))
    spec = f"{name}{sep}{','.join(values)}"
    return mangle(spec, data) if data.draw(st.integers(0, 3)) == 0 else spec
