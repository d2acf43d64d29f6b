"""``cldnav trace export --format parquet`` read back with DuckDB, as a fleet engineer would:
the Hive partitions, the row counts and a few values held to the traces they came from, and
the docs' example query ("Stalled plans per robot per hour")."""

from __future__ import annotations

import json
import re
import subprocess

import duckdb
import pytest
from mcap.reader import make_reader


def snake(status: str) -> str:
    """A status as the tables name it (`BadInput` -> `bad_input`)."""
    return re.sub(r"(?<!^)(?=[A-Z])", "_", status).lower()


def solves(path):
    with open(path, "rb") as f:
        return [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(topics=["/cldnav/solve"])]


@pytest.fixture(scope="module")
def exported(binary, traces, tmp_path_factory):
    """The daemon trace (robot: its prefix, from the file) and two simulated ones (robot given)."""
    out = tmp_path_factory.mktemp("parquet")
    chosen = {
        "daemon.mcap": None,
        "factory-cld.mcap": "sim-a",
        "factory-rda.mcap": "sim-b",
    }
    records = {}
    for name, robot in chosen.items():
        path = next(p for p in traces if p.name == name)
        args = [str(binary), "trace", "export", str(path), "--format", "parquet", "--out", str(out)]
        run = subprocess.run(args + (["--robot", robot] if robot else []), capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stdout + run.stderr
        assert "Parquet files under" in run.stdout, run.stdout
        records[name] = solves(path)
    return out, records


def test_the_tables_hold_every_record_under_its_robot_and_day(exported):
    out, records = exported
    con = duckdb.connect()
    table = f"read_parquet('{out}/solves/**/*.parquet', hive_partitioning = true)"
    rows = dict(con.sql(f"select robot, count(*) from {table} group by robot").fetchall())
    daemon_robot = next(r for r in rows if r.startswith("cldnav-pytest-"))
    assert rows == {daemon_robot: len(records["daemon.mcap"]), "sim-a": len(records["factory-cld.mcap"]),
                    "sim-b": len(records["factory-rda.mcap"])}
    # Simulated time starts at 0: those rows are of 1970-01-01; the daemon's of today (UTC).
    days = dict(con.sql(f"select robot, min(date)::varchar from {table} group by robot").fetchall())
    assert days["sim-a"] == "1970-01-01" and days[daemon_robot] > "2026-01-01", days
    files = {r for (r,) in con.sql(f"select distinct file from {table} where robot = 'sim-a'").fetchall()}
    assert files == {"factory-cld.mcap"}

    steps = f"read_parquet('{out}/plan_steps/**/*.parquet', hive_partitioning = true)"
    kept = sum(len(r["outcome"]["plan"]["states"]) for r in records["factory-cld.mcap"] if "outcome" in r)
    [(n,)] = con.sql(f"select count(*) from {steps} where robot = 'sim-a'").fetchall()
    assert n == kept > 0


def test_values_match_the_trace(exported):
    out, records = exported
    con = duckdb.connect()
    table = f"read_parquet('{out}/solves/**/*.parquet', hive_partitioning = true)"
    got = con.sql(
        f"select plan_sequence, status, solve_ms, mm_iterations, total, min_clearance_m, plan_kept, x, repair_rounds "
        f"from {table} where robot = 'sim-a' order by plan_sequence"
    ).fetchall()
    recs = records["factory-cld.mcap"]
    assert len(got) == len(recs)
    for row, rec in zip(got, recs):
        b = rec["brief"]
        assert row[0] == rec["plan_sequence"]
        assert row[1] == snake(b["status"]["status"])
        assert row[2] == b["solve_ms"] and row[3] == b["mm_iterations"] and row[4] == b["objective"]["total"]
        assert row[5] == b["min_clearance_m"] and row[6] == ("outcome" in rec)
        assert row[7] == rec["state"]["pose"][0]
        assert row[8] == b.get("repair_rounds", 0)  # the brief leaves it out while zero
    # The daemon trace's refusals: no pose (NULL), their reason kept.
    refused = con.sql(f"select x, reason from {table} where status = 'bad_input'").fetchall()
    assert len(refused) == sum(r["brief"]["status"]["status"] == "BadInput" for r in records["daemon.mcap"]) >= 2
    assert all(x is None and reason for x, reason in refused)


def test_the_docs_query_counts_stalled_plans_per_robot_per_hour(exported):
    out, records = exported
    query = f"""
        select robot, date_trunc('hour', time) as hour, count(*) as stalled
        from read_parquet('{out}/solves/**/*.parquet', hive_partitioning = true)
        where status = 'stalled' group by robot, hour order by robot, hour"""
    got = duckdb.connect().sql(query).fetchall()
    expected = sum(r["brief"]["status"]["status"] == "Stalled" for recs in records.values() for r in recs)
    assert sum(n for _, _, n in got) == expected
    # Any other status through the same query, so that it counts something.
    degraded = duckdb.connect().sql(query.replace("'stalled'", "'degraded'")).fetchall()
    assert sum(n for _, _, n in degraded) == sum(
        r["brief"]["status"]["status"] == "Degraded" for recs in records.values() for r in recs) > 0
