"""Every message of recorded traces validates against its channel's JSON schema, read back from
the file's own schema records (not from the Rust side), with the official ``mcap`` reader.

The validator is Python's ``jsonschema`` (the reference implementation, every draft) in this
suite rather than the Rust ``jsonschema`` crate: the Python suite already runs from ``cargo
test`` with a cached virtual environment, reads the files with the official MCAP reader as a
third party would, and adds no Rust dependency (the crate brings a regex engine, URL and
e-mail parsers and more into every build, for one test).

The schemas are meant to refuse what the writer does not write: the second half mutates real
messages one way each and checks that each is refused.
"""

from __future__ import annotations

import collections
import copy
import json
import subprocess

import jsonschema
import pytest
from mcap.reader import make_reader

TOPICS = {
    "/cldnav/solve": "cldnav.Solve",
    "/cldnav/config": "cldnav.Config",
    "/cldnav/scene": "foxglove.SceneUpdate",
    "/cldnav/trace_stats": "cldnav.TraceStats",
}


def read(path):
    """``{topic: (schema name, schema)}`` and ``[(topic, message)]`` of one trace."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {}
        for channel in summary.channels.values():
            record = summary.schemas[channel.schema_id]
            assert record.encoding == "jsonschema" and channel.message_encoding == "json", channel.topic
            schemas[channel.topic] = (record.name, json.loads(record.data))
        messages = [(ch.topic, json.loads(m.data)) for _, ch, m in reader.iter_messages()]
    return schemas, messages


def validator(schema):
    cls = jsonschema.validators.validator_for(schema, default=None)
    assert cls is jsonschema.Draft7Validator, f"the schema names draft-07, got {cls}"
    cls.check_schema(schema)
    return cls(schema)


def test_every_message_validates_against_its_channel_schema(traces):
    statuses = collections.Counter()
    counts = collections.Counter()
    for path in traces:
        schemas, messages = read(path)
        assert {t: name for t, (name, _) in schemas.items()} == TOPICS, path.name
        for topic, (_, schema) in schemas.items():
            assert schema.get("required") and schema.get("additionalProperties") is False, f"{topic}: not a real schema"
        validators = {topic: validator(schema) for topic, (_, schema) in schemas.items()}
        for i, (topic, message) in enumerate(messages):
            errors = sorted(validators[topic].iter_errors(message), key=lambda e: e.json_path)
            assert not errors, f"{path.name} message {i} on {topic}: " + "; ".join(
                f"{e.json_path}: {e.message[:200]}" for e in errors[:5]
            )
            counts[topic] += 1
            if topic == "/cldnav/solve":
                statuses[message["brief"]["status"]["status"]] += 1
                counts["plans kept"] += "outcome" in message
    assert all(counts[t] > 0 for t in TOPICS), counts
    assert 0 < counts["plans kept"] < counts["/cldnav/solve"], "records with and without their plan, both valid"
    assert counts["/cldnav/config"] >= len(traces) + 1, "the daemon trace has a second configuration"
    # What the recorded runs reach cheaply: plans, degraded plans, refusals and a collision.
    for status in ("Ok", "Degraded", "BadInput", "InCollision"):
        assert statuses[status] > 0, f"no {status} among {dict(statuses)}"
    print(f"validated {sum(counts.values())} messages {dict(counts)}, statuses {dict(statuses)}")


def test_the_daemon_trace_has_what_the_schemas_must_allow(traces):
    """Refusals carry a reason and no state; no obstacles means an infinite clearance (null)."""
    _, messages = read(next(p for p in traces if p.name == "daemon.mcap"))
    solves = [m for t, m in messages if t == "/cldnav/solve"]
    refused = [s for s in solves if s["brief"]["status"]["status"] == "BadInput"]
    assert len(refused) >= 2 and all(s["state"] is None and s["brief"]["status"]["reason"] for s in refused)
    assert all(s["outcome"]["status"] == s["brief"]["status"] for s in refused), "a refusal keeps its outcome"
    assert any("old" in s["brief"]["status"]["reason"] for s in refused), "the stale state"
    free = [s for s in solves if s["obstacles"] == [] and s["state"] is not None]
    assert free and all(s["brief"]["min_clearance_m"] is None for s in free), "no obstacle: no finite clearance"
    kept = [s for s in free if "outcome" in s]
    assert all(c is None for s in kept for c in s["outcome"]["plan"]["clearance"])


def first(messages, topic, where=lambda m: True):
    return copy.deepcopy(next(m for t, m in messages if t == topic and where(m)))


def _drop(d, *path):
    for key in path[:-1]:
        d = d[key]
    del d[path[-1]]


def _put(d, value, *path):
    for key in path[:-1]:
        d = d[key]
    d[path[-1]] = value


@pytest.fixture(scope="module")
def daemon_trace(traces):
    return read(next(p for p in traces if p.name == "daemon.mcap"))


MUTATIONS = {
    "status unknown": lambda m: _put(m, {"status": "Fine"}, "outcome", "status"),
    "BadInput without its reason": lambda m: _put(m, {"status": "BadInput"}, "outcome", "status"),
    "Ok with a reason": lambda m: _put(m, {"status": "Ok", "reason": "x"}, "outcome", "status"),
    "a field missing": lambda m: _drop(m, "outcome", "diagnostics", "solve_ms"),
    "a field more": lambda m: _put(m, 1, "outcome", "diagnostics", "solve_us"),
    "a number as a string": lambda m: _put(m, "3", "plan_sequence"),
    "a negative count": lambda m: _put(m, -1, "state_sequence"),
    "null where a number belongs": lambda m: _put(m, None, "outcome", "diagnostics", "objective", "total"),
    "a pose of two numbers": lambda m: _put(m, [1.0, 2.0], "state", "pose"),
    "an obstacle of two vertices": lambda m: _put(m, [[0.0, 0.0], [1.0, 0.0]], "obstacles", 0),
    "a vertex as an object": lambda m: _put(m, {"x": 0.0, "y": 0.0}, "obstacles", 0, 0),
    "a solver status unknown": lambda m: _put(m, "Sloved", "outcome", "diagnostics", "iterations", 0, "solver_status"),
    "a brief without its digest": lambda m: _drop(m, "brief", "plan_digest"),
    "a digest of 15 digits": lambda m: _put(m, "0123456789abcde", "brief", "plan_digest"),
    "a brief status unknown": lambda m: _put(m, {"status": "Fine"}, "brief", "status"),
    "a negative MM count": lambda m: _put(m, -1, "brief", "mm_iterations"),
    "a warm start named by a string": lambda m: _put(m, "7", "warm_controls_from"),
}


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_the_solve_schema_refuses_what_the_writer_never_writes(daemon_trace, name):
    schemas, messages = daemon_trace
    v = validator(schemas["/cldnav/solve"][1])
    message = first(
        messages,
        "/cldnav/solve",
        lambda m: m["state"] is not None and m["obstacles"] and m.get("outcome", {}).get("diagnostics", {}).get("iterations"),
    )
    assert v.is_valid(message)
    MUTATIONS[name](message)
    assert not v.is_valid(message), f"{name}: accepted"


# Each mutation gets the scene and the index of an entity that has lines.
SCENE_MUTATIONS = {
    "a line type beyond LINE_LIST": lambda m, k: _put(m, 5, "entities", k, "lines", 0, "type"),
    "nsec of a whole second": lambda m, k: _put(m, 1_000_000_000, "entities", 0, "timestamp", "nsec"),
    "a point without z": lambda m, k: _drop(m, "entities", k, "lines", 0, "points", 0, "z"),
    "a cube, never written": lambda m, k: _put(m, [{}], "entities", 0, "cubes"),
    "an entity without its id": lambda m, k: _drop(m, "entities", 0, "id"),
}


@pytest.mark.parametrize("name", sorted(SCENE_MUTATIONS))
def test_the_scene_schema_refuses_what_foxglove_would_not_read(daemon_trace, name):
    schemas, messages = daemon_trace
    v = validator(schemas["/cldnav/scene"][1])
    message = first(messages, "/cldnav/scene", lambda m: any(e["lines"] for e in m["entities"]))
    with_lines = next(k for k, e in enumerate(message["entities"]) if e["lines"])
    assert v.is_valid(message)
    SCENE_MUTATIONS[name](message, with_lines)
    assert not v.is_valid(message), f"{name}: accepted"


def test_config_and_stats_schemas_refuse_a_wrong_field(daemon_trace):
    schemas, messages = daemon_trace
    config = first(messages, "/cldnav/config")
    v = validator(schemas["/cldnav/config"][1])
    config["mission"]["scheme"] = "rda-turbo"
    assert not v.is_valid(config)
    stats = first(messages, "/cldnav/trace_stats")
    v = validator(schemas["/cldnav/trace_stats"][1])
    assert v.is_valid(stats)
    del stats["bytes"]
    assert not v.is_valid(stats)


def test_a_trace_with_the_old_schema_records_reads_the_same(binary, traces, tmp_path):
    """Before the schemas, the three cldnav channels had ``{"type": "object"}``: the messages
    were the same bytes. A trace rewritten that way (same messages, old schema records) reads
    and replays exactly like the new one."""
    from mcap.writer import CompressionType, Writer

    new = next(p for p in traces if p.name == "factory-cld.mcap")
    old = tmp_path / "old.mcap"
    with open(new, "rb") as f, open(old, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        w = Writer(out, compression=CompressionType.LZ4)
        w.start(profile="", library="cldnav 0.1.0")
        channel_ids = {}
        for ch in summary.channels.values():
            name = summary.schemas[ch.schema_id].name
            data = summary.schemas[ch.schema_id].data if name.startswith("foxglove.") else b'{"type":"object"}'
            schema_id = w.register_schema(name=name, encoding="jsonschema", data=data)
            channel_ids[ch.id] = w.register_channel(topic=ch.topic, message_encoding="json", schema_id=schema_id)
        for _, ch, m in reader.iter_messages(log_time_order=False):
            w.add_message(channel_ids[ch.id], log_time=m.log_time, data=m.data, publish_time=m.publish_time, sequence=m.sequence)
        w.finish()

    def run(*args):
        r = subprocess.run([str(binary), "trace", *args], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
        return r.stdout

    assert json.loads(run("summary", str(old), "--json")) == json.loads(run("summary", str(new), "--json"))
    replay = json.loads(run("replay", str(old), "--json"))
    assert replay["replayed"] > 0 and replay["max_abs_diff"] == 0.0 and replay["refused"] == 0, replay
    assert replay == json.loads(run("replay", str(new), "--json"))
