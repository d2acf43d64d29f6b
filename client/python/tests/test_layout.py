"""The ctypes mirrors, enums, capacities and service settings against ``cldnav schema layout --json``."""

from __future__ import annotations

import ctypes
import re

import iceoryx2 as iox2

from cldnav_client import wire

SCALARS = {ctypes.c_uint8: "u8", ctypes.c_uint32: "u32", ctypes.c_uint64: "u64", ctypes.c_double: "f64"}


def element_and_shape(t) -> tuple[str, list[int]]:
    """A ctypes field type as the layout JSON spells it: element name and array shape."""
    shape = []
    while issubclass(t, ctypes.Array):
        shape.append(t._length_)
        t = t._type_
    if t in SCALARS:
        return SCALARS[t], shape
    return t.__name__, shape


def upper_snake(name: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).upper()


def test_every_wire_type_matches(layout):
    mirrors = {t.__name__: t for t in wire.WIRE_TYPES}
    assert sorted(mirrors) == sorted(t["name"] for t in layout["types"]), "a wire type without a mirror, or a mirror too many"
    for t in layout["types"]:
        m = mirrors[t["name"]]
        assert m.type_name() == t["type_name"], t["name"]
        assert iox2.get_type_name(m) == t["type_name"], "iceoryx2 must see the Rust type name"
        assert ctypes.sizeof(m) == t["size"], t["name"]
        assert ctypes.alignment(m) == t["align"], t["name"]
        assert [f[0] for f in m._fields_] == [f["name"] for f in t["fields"]], t["name"]
        for f, (name, ftype) in zip(t["fields"], m._fields_):
            descriptor = getattr(m, name)
            where = f"{t['name']}.{name}"
            assert descriptor.offset == f["offset"], where
            assert descriptor.size == f["size"], where
            assert element_and_shape(ftype) == (f["element"], f["shape"]), where


def test_codes_match(layout):
    for enum, key in (
        (wire.PlanStatus, "status_codes"),
        (wire.Progress, "progress_codes"),
        (wire.ControlKind, "control_kinds"),
        (wire.SchemeCode, "scheme_codes"),
    ):
        rust = {upper_snake(c["name"]): c["value"] for c in layout[key]}
        python = {m.name: m.value for m in enum}
        assert python == rust, f"{enum.__name__} differs from the Rust {key}"


def test_constants_and_services_match(layout):
    assert wire.CAPACITIES == layout["capacities"]
    assert wire.WAKE_EVENTS == layout["wake_events"]
    assert wire.DEFAULT_PREFIX == layout["default_prefix"]
    assert layout["user_header"] == "()"
    rust = {s["leaf"]: {"pattern": s["pattern"], "payloads": s["payloads"], "settings": s["settings"]} for s in layout["services"]}
    assert wire.SERVICES == rust, "service settings differ: every process must open a service with the same settings"
