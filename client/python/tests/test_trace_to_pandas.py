"""``examples/trace_to_pandas.py`` on recorded traces: run as a user runs it (summary, plot,
CSV), and its DataFrame held to the trace it was read from."""

from __future__ import annotations

import json
import math
import pathlib
import subprocess
import sys

import pandas as pd
from mcap.reader import make_reader

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "trace_to_pandas.py"
sys.path.insert(0, str(EXAMPLE.parent))

import trace_to_pandas  # noqa: E402


def solves(path):
    with open(path, "rb") as f:
        return [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(topics=["/cldnav/solve"])]


def test_the_example_prints_a_summary_and_plots(traces, tmp_path):
    trace = next(p for p in traces if p.name == "factory-cld.mcap")
    png, csv = tmp_path / "solve.png", tmp_path / "solves.csv"
    run = subprocess.run(
        [sys.executable, str(EXAMPLE), str(trace), "--plot", str(png), "--csv", str(csv)],
        capture_output=True, text=True, timeout=120,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    n = len(solves(trace))
    assert run.stdout.startswith(f"solves: {n} over "), run.stdout
    assert "solve time ms: mean" in run.stdout and "MM iterations: mean" in run.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert len(pd.read_csv(csv)) == n


def test_the_dataframe_holds_every_solve_as_recorded(traces):
    for trace in traces:
        records = solves(trace)
        frame = trace_to_pandas.load(str(trace))
        assert len(frame) == len(records), trace.name
        assert frame["plan_kept"].any(), trace.name
        for (_, r), rec in zip(frame.iterrows(), records):
            brief = rec["brief"]
            assert r["status"] == brief["status"]["status"]
            assert r["solve_ms"] == brief["solve_ms"] and r["mm_iterations"] == brief["mm_iterations"]
            assert r["objective_total"] == brief["objective"]["total"]
            assert r["objective_c1"] == brief["objective"]["c1"]
            assert r["plan_kept"] == ("outcome" in rec)
            if "outcome" not in rec:
                assert math.isnan(r["sum_rate"])
                continue
            # Where the record keeps its plan, the brief says what the plan says.
            diag = rec["outcome"]["diagnostics"]
            assert r["mm_iterations"] == len(diag["iterations"]) and r["solve_ms"] == diag["solve_ms"]
            clearance = rec["outcome"]["plan"]["clearance"]
            if not clearance:
                assert math.isnan(r["min_clearance_m"])
            elif all(c is None for c in clearance):
                assert r["min_clearance_m"] == math.inf
            else:
                assert r["min_clearance_m"] == min(c for c in clearance if c is not None)


def test_a_file_cut_short_keeps_what_came_before(traces, tmp_path):
    trace = next(p for p in traces if p.name == "factory-cld.mcap")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(trace.read_bytes()[: trace.stat().st_size // 2])
    run = subprocess.run([sys.executable, str(EXAMPLE), str(cut)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and "ends early" in run.stderr, run.stdout + run.stderr
    kept = int(run.stdout.split()[1])
    assert 0 < kept < len(solves(trace))
    junk = tmp_path / "junk.mcap"
    junk.write_text("not a trace")
    run = subprocess.run([sys.executable, str(EXAMPLE), str(junk)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "not an MCAP file" in run.stderr
