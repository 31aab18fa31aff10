"""One source per parameter: a configuration key's name, default and check are one dataclass field.

A part's parameters are a frozen dataclass beside the code it configures (``fqhma.fuzzy.circle.UnitCircle``,
``fqhma.tracking.filter.TrackerParams``, ...). Each field is declared with :func:`param`, whose
:class:`Spec` says what values are allowed; the field's name is the key of ``conf/<group>/`` and its
default is that file's value (``tests/test_config.py`` checks both). ``__post_init__`` calls
:func:`check_fields`, so a bad value is refused whether it comes from the configuration or from code.
:func:`from_config` reads one group of the composed configuration into its dataclass: unknown keys,
missing keys and bad values raise :class:`ConfigError`, one line naming the key, the value and what is
allowed. ``fqhma.checks`` runs it over every group.
"""
from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields, is_dataclass
from typing import Callable

from omegaconf import DictConfig, ListConfig, OmegaConf


class ConfigError(ValueError):
    """A configuration value is out of range; the message names the key, the value and what is allowed."""


def is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def is_num(v) -> bool:
    """A finite int or float (not a bool): config numbers are never inf or NaN."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


# ---------------------------------------------------------------------------------------------- specs
@dataclass(frozen=True)
class Spec:
    """A check of one value and the words that say what it allows ("an integer >= 1")."""

    check: Callable
    allowed: str

    def __call__(self, v) -> bool:
        try:
            return bool(self.check(v))
        except Exception:  # a value of the wrong type is out of range too
            return False

    def with_words(self, allowed: str) -> "Spec":
        return Spec(self.check, allowed)

    def or_null(self, meaning: str = "") -> "Spec":
        return Spec(lambda v: v is None or self(v), f"null{meaning} or {self.allowed}")


def _bounds(lo, hi, lo_open, hi_open) -> str:
    if lo is not None and hi is not None:
        return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if lo is not None:
        return f" {'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        return f" {'<' if hi_open else '<='} {hi:g}"
    return ""


def _within(v, lo, hi, lo_open, hi_open) -> bool:
    return ((lo is None or (v > lo if lo_open else v >= lo))
            and (hi is None or (v < hi if hi_open else v <= hi)))


def integer(lo=None, hi=None, unit: str = "") -> Spec:
    """An int (not a bool) in the closed range ``[lo, hi]`` (either end may be open-ended: None)."""
    return Spec(lambda v: is_int(v) and _within(v, lo, hi, False, False),
                f"an integer{_bounds(lo, hi, False, False)}{f' ({unit})' if unit else ''}")


def number(lo=None, hi=None, *, lo_open=False, hi_open=False, unit: str = "") -> Spec:
    """A finite int or float in the range given (``lo_open``/``hi_open``: that end excluded)."""
    return Spec(lambda v: is_num(v) and _within(v, lo, hi, lo_open, hi_open),
                f"a number{_bounds(lo, hi, lo_open, hi_open)}{f' ({unit})' if unit else ''}")


def one_of(values) -> Spec:
    values = tuple(values)
    return Spec(lambda v: isinstance(v, str) and v in values, " | ".join(values))


BOOLEAN = Spec(lambda v: isinstance(v, bool), "true | false")
TEXT = Spec(lambda v: isinstance(v, str) and v != "", "a non-empty string")
MAPPING = Spec(lambda v: isinstance(v, dict), "a mapping")


def names(allowed=None, *, least: int = 1, what: str = "names") -> Spec:
    """A list of at least ``least`` distinct strings (from ``allowed`` when given)."""
    def ok(v):
        return (isinstance(v, (list, tuple)) and len(v) >= least and len(set(v)) == len(v)
                and all(isinstance(x, str) and x and (allowed is None or x in allowed) for x in v))

    of = f" of {', '.join(allowed)}" if allowed is not None else ""
    return Spec(ok, f"a list of at least {least} distinct {what}{of}")


def numbers(item: Spec, *, least: int = 1) -> Spec:
    """A list of at least ``least`` values each allowed by ``item``."""
    return Spec(lambda v: isinstance(v, (list, tuple)) and len(v) >= least and all(item(x) for x in v),
                f"a list of at least {least} of {item.allowed.removeprefix('a ').removeprefix('an ')}")


# ---------------------------------------------------------------------------------------------- fields
def param(default=MISSING, spec: Spec | None = None, *, factory=MISSING, each=None, optional: bool = False):
    """A dataclass field that is a configuration key: its default, its :class:`Spec`; ``factory``
    builds a mutable default (a nested parameter dataclass is its own factory); ``each``: the
    dataclass of every value of a mapping field (``synthetic.environments.<name>``); ``optional``: the
    key may be left out of the configuration (it then takes its default)."""
    md = {"spec": spec, "each": each, "optional": optional}
    if factory is not MISSING:
        return field(default_factory=factory, metadata=md)
    return field(default=default, metadata=md)


def invalid(key: str, value, allowed: str) -> ConfigError:
    return ConfigError(f"config key {key!r} = {value!r} is invalid: allowed {allowed}")


def group_of(obj) -> str:
    return getattr(type(obj), "GROUP", type(obj).__name__)


def check_fields(obj) -> None:
    """Raise ConfigError for the first field of dataclass ``obj`` its :class:`Spec` refuses."""
    for f in fields(obj):
        spec = f.metadata.get("spec")
        v = getattr(obj, f.name)
        if spec is not None and not spec(v):
            raise invalid(f"{group_of(obj)}.{f.name}", v, spec.allowed)


def nested(f):
    """The parameter dataclass of a nested field (its factory), else None."""
    return f.default_factory if f.default_factory is not MISSING and is_dataclass(f.default_factory) else None


def plain(value):
    """A configuration value as plain Python (OmegaConf containers resolved into dicts and lists)."""
    if isinstance(value, (DictConfig, ListConfig)):
        return OmegaConf.to_container(value, resolve=True)
    return value


def select(cfg, key: str):
    """``cfg[key]`` (dotted) as plain Python; ConfigError if the key is absent."""
    v = OmegaConf.select(cfg, key, throw_on_missing=False, default="<missing>") if not isinstance(cfg, dict) \
        else _select_dict(cfg, key)
    if isinstance(v, str) and v == "<missing>":
        raise ConfigError(f"config key {key!r} is missing")
    return plain(v)


def _select_dict(d, key):
    for k in key.split("."):
        if not isinstance(d, dict) or k not in d:
            return "<missing>"
        d = d[k]
    return d


def from_config(cls, cfg, key: str):
    """The dataclass ``cls`` built from the group ``key`` of ``cfg`` (every key checked)."""
    return build(cls, select(cfg, key), key)


def build(cls, d, key: str, partial: bool = False):
    """``cls(**d)`` after checking every key of the mapping ``d`` (named ``key`` in messages):
    unknown and missing keys (unless ``partial``: then the defaults) and refused values raise
    ConfigError; ints become floats where the default is a float, lists tuples where it is a tuple;
    nested parameter dataclasses recurse."""
    allowed = [f.name for f in fields(cls) if f.init]
    if not isinstance(d, dict):
        raise invalid(key, d, f"a mapping of {', '.join(allowed)}")
    unknown = sorted(set(d) - set(allowed), key=str)
    if unknown:
        raise ConfigError(f"config key '{key}.{unknown[0]}' is unknown: the keys of {key} are {', '.join(allowed)}")
    kw = {}
    for f in fields(cls):
        if not f.init:
            continue
        k = f"{key}.{f.name}"
        if f.name not in d:
            if partial or f.metadata.get("optional"):
                continue
            raise ConfigError(f"config key {k!r} is missing")
        kw[f.name] = _value(f, d[f.name], k, partial)
    try:
        return cls(**kw)
    except ConfigError:
        raise
    except (TypeError, ValueError) as e:
        raise ConfigError(f"config {key}: {e}") from None


def _value(f, v, key, partial=False):
    sub, each, spec = nested(f), f.metadata.get("each"), f.metadata.get("spec")
    if sub is not None:
        return v if isinstance(v, sub) else build(sub, v, key, partial)
    if spec is not None and not spec(v):
        raise invalid(key, v, spec.allowed)
    if each is not None:
        return {name: build(each, e, f"{key}.{name}") for name, e in v.items()}
    if isinstance(f.default, float) and is_int(v):
        return float(v)
    if isinstance(f.default, tuple) and isinstance(v, list):
        return tuple(v)
    return v


def defaults(cls) -> dict:
    """The defaults of a parameter dataclass as a configuration mapping (nested groups as mappings,
    tuples as lists); fields without a default are left out."""
    out = {}
    for f in fields(cls):
        if not f.init:
            continue
        if nested(f) is not None:
            out[f.name] = defaults(nested(f))
        elif f.default is not MISSING:
            out[f.name] = list(f.default) if isinstance(f.default, tuple) else f.default
        elif f.default_factory is not MISSING:
            v = f.default_factory()
            out[f.name] = ({k: as_mapping(e) for k, e in v.items()} if f.metadata.get("each") else v)
    return out


def as_mapping(obj) -> dict:
    """A parameter dataclass's values as a configuration mapping."""
    out = {}
    for f in fields(obj):
        if not f.init:
            continue
        out[f.name] = _plain_value(getattr(obj, f.name))
    return out


def _plain_value(v):
    if is_dataclass(v):
        return as_mapping(v)
    if isinstance(v, dict):
        return {k: _plain_value(e) for k, e in v.items()}
    return list(v) if isinstance(v, tuple) else v


def spec_of(cls, name: str) -> Spec:
    """The :class:`Spec` of the field ``name`` of the parameter dataclass ``cls``."""
    return next(f.metadata["spec"] for f in fields(cls) if f.name == name)


def checked(cfg, key: str, spec: Spec):
    """``cfg[key]`` (dotted) as plain Python after its :class:`Spec` (that of the field that owns the key)."""
    v = select(cfg, key)
    if not spec(v):
        raise invalid(key, v, spec.allowed)
    return v


def require(cfg, key: str, check, allowed: str):
    """Return ``cfg[key]`` (dotted) after ``check(value)``; else ConfigError naming key, value, allowed."""
    value = OmegaConf.select(cfg, key, throw_on_missing=False, default="<missing>")
    if not Spec(check, allowed)(value) or (isinstance(value, str) and value == "<missing>"):
        raise invalid(key, value, allowed)
    return value
