"""Checking parameter values: types, sizes, and the shape of parameter files and dicts.

What :mod:`vif_mujoco.model.params` validates before its rules between values: each field's
type (numpy numbers accepted like Python's; ``Springs(k_s="abc")`` and ``Sim(duration=None)``
are ParamErrors naming the field), the size of a run (an absurd duration, timestep or record
period is refused up front, naming the limit), and the shape of a nested dict such as a TOML
file (a scalar where a table belongs, an unknown key).
"""

from __future__ import annotations

import dataclasses
import functools
import numbers
import typing
from typing import Any

import numpy as np

from ..errors import ParamError


def _sections() -> dict[str, type]:
    from .params import SECTIONS  # the sections are defined there, validated here

    return SECTIONS


#: Size limits of one run, checked on construction so that an absurd duration, timestep or
#: record period is refused up front (naming the limit) instead of exhausting memory or running
#: for years. Governor samples: at ~10 us each (governor and MuJoCo steps) 1e8 samples are
#: about 20 minutes of wall time.
MAX_SAMPLES = 10**8
#: Integration steps (``sim.duration / sim.timestep``): 1e9 RK4 steps of ~9 us are 2.5 hours.
MAX_STEPS = 10**9
#: Recorded samples (``sim.duration / sim.record_period``): 7 raw and 2 derived float64 columns
#: each, so 1e7 samples are ~0.7 GB in memory and ~1 GB of CSV.
MAX_RECORDS = 10**7
#: Governor delay-line length (``governor.delay / sample period``), one command per sample.
MAX_DELAY_SAMPLES = 10**6
#: Points of a load profile (``load.times``): a measured profile logged at 1 kHz for over
#: 16 minutes. The backends hold a few numbers per point, but every run's parameters carry
#: the lists (a sweep sends and journals them per run).
MAX_LOAD_POINTS = 10**6


@functools.cache
def _field_types(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


#: Field types whose values need nothing done when they already have the type.
_PLAIN = (float, bool, str)


def _coerce_fields(section: str, obj: Any) -> None:
    """Check every field of a section against its annotation, storing Python values.

    numpy numbers are accepted like Python's (``np.int64(3)`` for a float field is ``3.0``);
    anything else of the wrong type (``"abc"``, ``None``) is a ParamError naming the field.
    """
    for name, ftype in _field_types(type(obj)).items():
        v = getattr(obj, name)
        c = _coerce(f"{section}.{name}", ftype, v)
        if c is not v:
            object.__setattr__(obj, name, c)


def _show(value: Any, limit: int = 60) -> str:
    """A value's repr for a message, shortened if long."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _coerce(name: str, ftype: Any, value: Any) -> Any:
    """Check a value's type against the field's annotation and return it as that type.

    Integers are accepted for floats, numpy scalars like Python numbers, numpy arrays and
    tuples like lists. The value itself is returned when it already has the type.
    """
    if type(value) is ftype and ftype in _PLAIN:  # the common case, first
        return value
    if ftype is bool:
        if not isinstance(value, bool | np.bool_):
            raise ParamError(f"{name} = {_show(value)}: must be true or false")
        return value if type(value) is bool else bool(value)
    if ftype is float:
        if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
            raise ParamError(f"{name} = {_show(value)}: must be a number")
        if type(value) is float:
            return value
        try:
            return float(value)
        except OverflowError:
            raise ParamError(f"{name} = {_show(value)}: too large for a number") from None
    if ftype is str:
        if not isinstance(value, str):
            raise ParamError(f"{name} = {_show(value)}: must be a string")
        return value
    if typing.get_origin(ftype) is tuple:
        if isinstance(value, np.ndarray) and value.ndim == 1:
            value = value.tolist()
        if not isinstance(value, list | tuple):
            raise ParamError(f"{name} = {_show(value)}: must be a list of numbers")
        out = tuple(_coerce(f"{name}[{i}]", float, v) for i, v in enumerate(value))
        return value if type(value) is tuple and all(
            a is b for a, b in zip(out, value, strict=True)) else out
    raise TypeError(f"unsupported field type {ftype} for {name}")  # pragma: no cover


def field_type(key: str) -> Any:
    """The type of parameter ``key`` (``SECTION.FIELD``), e.g. ``float``.

    Raises:
        ParamError: if ``key`` names no parameter.
    """
    section, _, name = key.partition(".")
    hints = _field_types(_sections()[section]) if section in _sections() else {}
    if name not in hints:
        raise ParamError(f"{key}: not a parameter (SECTION.FIELD, e.g. springs.k_s)")
    return hints[name]


def check_value(key: str, value: Any) -> None:
    """Check that ``value`` has the type of parameter ``key`` (``SECTION.FIELD``).

    Raises:
        ParamError: for an unknown key or a value of the wrong type, naming the key.
    """
    _coerce(key, field_type(key), value)


def is_list_field(key: str) -> bool:
    """Whether parameter ``key`` holds a list (``load.times``, ``load.torques``)."""
    return typing.get_origin(field_type(key)) is tuple


def decode(data: Any, where: str = "") -> dict[str, dict[str, Any]]:
    """Check the shape and types of a nested parameter dict; return it with Python values.

    Every section must be a known name holding a table, every key a field of it, every value
    of the field's type. Rules between values (``r_min < r_max``, ...) are the dataclasses'.

    Args:
        data: ``{section: {field: value}}``, e.g. read from TOML.
        where: what the dict came from (``"config file x.toml"``), put in front of messages.

    Raises:
        ParamError: naming the section or key (and ``where``) and what is wrong.
    """
    sections = _sections()
    pre = f"{where}: " if where else ""
    if not isinstance(data, dict):
        raise ParamError(f"{pre}expected tables of key = value, not {type(data).__name__}")
    out: dict[str, dict[str, Any]] = {}
    for sname, sdata in data.items():
        if sname not in sections:
            raise ParamError(f"{pre}unknown section [{sname}]; known: {', '.join(sections)}")
        if not isinstance(sdata, dict):
            raise ParamError(f"{pre}{sname} = {_show(sdata)}: [{sname}] must be a table of "
                             "key = value")
        cls = sections[sname]
        hints = _field_types(cls)
        sec = {}
        for key, value in sdata.items():
            if key not in hints:
                known = ", ".join(f.name for f in dataclasses.fields(cls))
                raise ParamError(f"{pre}unknown key {sname}.{key}; known keys: {known}")
            try:
                sec[key] = _coerce(f"{sname}.{key}", hints[key], value)
            except ParamError as exc:
                raise ParamError(f"{pre}{exc}") from None
        out[sname] = sec
    return out


def check_sizes(p: Any, Ts: float) -> None:
    """Refuse a run whose sample, step, record or delay counts exceed the limits.

    Args:
        p: the :class:`~vif_mujoco.model.params.Params` (its sections already valid).
        Ts: its governor sample period [s].

    Raises:
        ParamError: naming the parameters, the count and the limit.
    """
    s = p.sim
    period = (f"governor.sample_period = {Ts:g} s" if p.governor.sample_period
              else f"a governor sample period of sim.timestep = {Ts:g} s")
    counts = (
        (s.duration / s.record_period, MAX_RECORDS, "MAX_RECORDS", "recorded samples per run",
         f"sim.duration = {s.duration:g} s over sim.record_period = {s.record_period:g} s"),
        (s.duration / Ts, MAX_SAMPLES, "MAX_SAMPLES", "governor samples per run",
         f"sim.duration = {s.duration:g} s over {period}"),
        (s.duration / s.timestep, MAX_STEPS, "MAX_STEPS", "integration steps per run",
         f"sim.duration = {s.duration:g} s over sim.timestep = {s.timestep:g} s"),
        (p.governor.delay / Ts, MAX_DELAY_SAMPLES, "MAX_DELAY_SAMPLES",
         "samples of governor delay per run",
         f"governor.delay = {p.governor.delay:g} s over {period}"),
    )
    for n, limit, name, what, how in counts:
        if not n <= limit:
            raise ParamError(f"{how} is {n:.3g} {what}: above the limit of "
                             f"{limit:.0e} (vif_mujoco.model.params.{name})")
