"""Golden CDR bytes of ROS 2 messages, as rclpy (Fast DDS typesupport) writes them.

stdin:  a JSON list of {"type": "geometry_msgs/msg/Twist", "value": {...}}, where
        value holds the message's fields by their ROS names (nested messages as
        objects, arrays and sequences as lists, uint8[] / byte[] as lists of ints).
        Fields left out keep their defaults. A float may also be given as the
        string "inf", "-inf" or "nan" (JSON has no literal for them).
stdout: a JSON list of lowercase hex strings, one per input message, of
        rclpy.serialization.serialize_message: the full bytes, the 4-byte
        encapsulation header included, with the alignment padding set to zero.

Fast CDR leaves its padding bytes uninitialised (they change from run to run),
so the CDR layout is walked here to find and zero them; the walk must end
exactly at the serialized length, which checks the layout against Fast CDR.

An unknown type or field, or a value of the wrong kind, exits 1 with the
reason on stderr. No ROS networking: serialization needs no rclpy.init.
"""

import importlib
import json
import math
import os
import sys

os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

from rclpy.serialization import serialize_message  # noqa: E402
from rosidl_parser.definition import (  # noqa: E402
    AbstractGenericString,
    AbstractNestedType,
    Array,
    BasicType,
    BoundedString,
    NamespacedType,
    UnboundedString,
)

FLOAT_TYPES = {"float", "double"}
# char and wchar (one-character strings in Python) occur in none of the types tested.
INTEGER_TYPES = {
    "octet", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64",
}
SPECIAL_FLOATS = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}
# Size, and alignment, of each primitive in XCDR1 (what rmw_fastrtps writes):
# aligned to its own size, relative to the end of the encapsulation header.
CDR_SIZES = {
    "boolean": 1, "octet": 1, "int8": 1, "uint8": 1,
    "int16": 2, "uint16": 2,
    "int32": 4, "uint32": 4, "float": 4,
    "int64": 8, "uint64": 8, "double": 8,
}
ENCAPSULATION_HEADER = 4


class GoldenError(Exception):
    """A type, field or value that the input names wrongly; the message says where."""


def message_class(type_name):
    """The generated class of 'pkg/msg/Name'."""
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg" or not all(parts):
        raise GoldenError(f"type {type_name!r} is not of the form pkg/msg/Name")
    try:
        module = importlib.import_module(f"{parts[0]}.msg")
    except ImportError:
        raise GoldenError(f"unknown message package {parts[0]!r} (in {type_name!r})") from None
    cls = getattr(module, parts[2], None)
    if cls is None or not hasattr(cls, "get_fields_and_field_types"):
        raise GoldenError(f"unknown message type {type_name!r}")
    return cls


def namespaced_class(slot_type):
    return message_class("/".join([*slot_type.namespaces, slot_type.name]))


def build_message(cls, value, path):
    """A new cls with the fields of the dict value set, recursively."""
    if not isinstance(value, dict):
        raise GoldenError(f"{path}: expected an object for {cls.__name__}, got {value!r}")
    msg = cls(check_fields=True)  # the generated setters then check kinds, ranges and lengths
    slots = dict(zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES))
    for name, field_value in value.items():
        if name not in slots:
            raise GoldenError(f"{path}: {cls.__name__} has no field {name!r}")
        field_path = f"{path}.{name}"
        converted = convert(slots[name], field_value, field_path)
        try:
            setattr(msg, name, converted)
        except (AssertionError, OverflowError, TypeError, ValueError) as err:
            raise GoldenError(f"{field_path}: {err}") from None
    return msg


def convert(slot_type, value, path):
    """value (from JSON) as the Python value that the generated setter takes."""
    if isinstance(slot_type, NamespacedType):
        return build_message(namespaced_class(slot_type), value, path)
    if isinstance(slot_type, AbstractNestedType):
        if not isinstance(value, list):
            raise GoldenError(f"{path}: expected a list, got {value!r}")
        return [convert(slot_type.value_type, v, f"{path}[{i}]") for i, v in enumerate(value)]
    if isinstance(slot_type, AbstractGenericString):
        if not isinstance(value, str):
            raise GoldenError(f"{path}: expected a string, got {value!r}")
        return value
    if isinstance(slot_type, BasicType):
        return convert_basic(slot_type.typename, value, path)
    raise GoldenError(f"{path}: unsupported field type {slot_type!r}")


def convert_basic(typename, value, path):
    if typename == "boolean":
        if not isinstance(value, bool):
            raise GoldenError(f"{path}: expected true or false, got {value!r}")
        return value
    if typename in FLOAT_TYPES:
        if isinstance(value, str) and value in SPECIAL_FLOATS:
            return SPECIAL_FLOATS[value]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise GoldenError(f"{path}: expected a number, got {value!r}")
        return float(value)
    if typename in INTEGER_TYPES:
        if isinstance(value, bool) or not isinstance(value, int):
            raise GoldenError(f"{path}: expected an integer, got {value!r}")
        # byte (octet) fields take one-byte bytes objects.
        if typename == "octet":
            if not 0 <= value <= 255:
                raise GoldenError(f"{path}: byte out of range: {value}")
            return bytes([value])
        return value
    raise GoldenError(f"{path}: unsupported basic type {typename!r}")


class CdrLayout:
    """Walks a message as XCDR1 lays it out, collecting the padding byte offsets."""

    def __init__(self):
        self.offset = 0
        self.padding = []

    def align(self, size):
        pad = -self.offset % size
        self.padding.extend(range(self.offset, self.offset + pad))
        self.offset += pad

    def primitive(self, typename, count=1):
        if typename not in CDR_SIZES:
            raise GoldenError(f"no CDR layout for {typename!r}")
        if count:
            self.align(CDR_SIZES[typename])
            self.offset += CDR_SIZES[typename] * count

    def message(self, msg):
        for name, slot_type in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
            self.field(slot_type, getattr(msg, name))

    def field(self, slot_type, value):
        if isinstance(slot_type, NamespacedType):
            self.message(value)
        elif isinstance(slot_type, AbstractNestedType):
            if not isinstance(slot_type, Array):
                self.primitive("uint32")  # sequence length
            self.elements(slot_type.value_type, value)
        elif isinstance(slot_type, (UnboundedString, BoundedString)):
            self.primitive("uint32")  # length, the terminating NUL included
            self.offset += len(value.encode("utf-8")) + 1
        elif isinstance(slot_type, BasicType):
            self.primitive(slot_type.typename)
        else:
            raise GoldenError(f"no CDR layout for {slot_type!r}")

    def elements(self, value_type, values):
        if isinstance(value_type, BasicType):
            self.primitive(value_type.typename, len(values))
        else:
            for value in values:
                self.field(value_type, value)


def serialize_zero_padded(msg):
    data = bytearray(serialize_message(msg))
    layout = CdrLayout()
    layout.message(msg)
    if ENCAPSULATION_HEADER + layout.offset != len(data):
        raise GoldenError(
            f"CDR layout of {type(msg).__name__} ends at {layout.offset} bytes, "
            f"Fast CDR wrote {len(data) - ENCAPSULATION_HEADER}"
        )
    for offset in layout.padding:
        data[ENCAPSULATION_HEADER + offset] = 0
    return bytes(data)


def golden_hex(entries):
    if not isinstance(entries, list):
        raise GoldenError("input must be a JSON list of {type, value} objects")
    out = []
    for i, entry in enumerate(entries):
        if (not isinstance(entry, dict) or set(entry) - {"type", "value"}
                or not isinstance(entry.get("type"), str)):
            raise GoldenError(f'[{i}]: expected {{"type": ..., "value": {{...}}}}, got {entry!r}')
        cls = message_class(entry["type"])
        msg = build_message(cls, entry.get("value", {}), f"[{i}] {entry['type']}")
        out.append(serialize_zero_padded(msg).hex())
    return out


def main():
    try:
        entries = json.load(sys.stdin)
        json.dump(golden_hex(entries), sys.stdout)
    except json.JSONDecodeError as err:
        print(f"golden.py: input is not JSON: {err}", file=sys.stderr)
        return 1
    except GoldenError as err:
        print(f"golden.py: {err}", file=sys.stderr)
        return 1
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
