"""Checks of the composed configuration: every key's type and range, before any work.

A part's ``*_params(cfg)`` (beside the object it configures: ``fqhma.fuzzy.circle.circle_params``,
``fqhma.recognition.qnt.qnt_params``, ``fqhma.data.silhouettes.subtraction_params``,
``fqhma.tracking.filter.tracking_params``) reads one group of the composed configuration with
:func:`require` and returns that object's keyword arguments; a bad value raises :class:`ConfigError` naming
the key, the value and what is allowed.
"""
from __future__ import annotations

import math

from omegaconf import DictConfig, OmegaConf


class ConfigError(ValueError):
    """A configuration value is out of range; the message names the key, the value and what is allowed."""


def require(cfg: DictConfig, key: str, check, allowed: str):
    """Return ``cfg[key]`` (dotted) after ``check(value)``; else ConfigError naming key, value, allowed."""
    value = OmegaConf.select(cfg, key, throw_on_missing=False, default="<missing>")
    ok = False
    if value != "<missing>":
        try:
            ok = bool(check(value))
        except Exception:  # a value of the wrong type is out of range too
            ok = False
    if not ok:
        raise ConfigError(f"config key {key!r} = {value!r} is invalid: allowed {allowed}")
    return value


def is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def is_num(v) -> bool:
    """A finite int or float (not a bool): config numbers are never inf or NaN."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
