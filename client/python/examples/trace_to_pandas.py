"""Loads the solves of a cldnav MCAP trace into a pandas DataFrame, prints a summary, and plots
solve time against step.

    python examples/trace_to_pandas.py TRACE.mcap [--plot out.png] [--csv out.csv]

Reads the file with the official ``mcap`` reader (``pip install mcap pandas matplotlib``, or the
package's ``traces`` extra); each ``/cldnav/solve`` message is one row (JSON, its schema is in
the file: ``cldnav.Solve``). A file cut short (the daemon killed) is read up to its last
complete chunk, with a warning.
"""

from __future__ import annotations

import argparse
import json
import math
import struct
import sys
from typing import Iterator

import pandas as pd
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader

SOLVE_TOPIC = "/cldnav/solve"
MAGIC = b"\x89MCAP0\r\n"
TERMS = ("c0", "c1", "c2", "c3", "speed", "smoothness", "other", "total")


def solve_messages(path: str) -> Iterator[dict]:
    """The decoded ``/cldnav/solve`` messages, in file order."""
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise McapError("no MCAP magic at the start")
        f.seek(0)
        # File order (the order of the solves), streamed: a file cut short keeps what came before.
        reader = NonSeekingReader(f, validate_crcs=True)
        try:
            for _, channel, message in reader.iter_messages(topics=[SOLVE_TOPIC], log_time_order=False):
                yield json.loads(message.data)
        except (McapError, EOFError, struct.error) as e:  # cut short: keep what was read
            print(f"warning: {path} ends early ({type(e).__name__}: {e}); read what came before", file=sys.stderr)


def _min_clearance(rec: dict, brief: dict) -> float:
    """Smallest clearance over the horizon: infinite with no obstacle in the world, NaN for a
    refused input (no plan)."""
    c = brief["min_clearance_m"]
    if c is not None:
        return c
    return math.nan if rec["state"] is None else math.inf


def _brief(rec: dict) -> dict:
    """The record's brief; a record written before briefs existed has only its whole outcome,
    and gets the same numbers from it."""
    if "brief" in rec:
        return rec["brief"]
    o = rec["outcome"]
    d = o["diagnostics"]
    finite = [c for c in o["plan"]["clearance"] if c is not None]
    return {
        "status": o["status"], "seed": d["seed"], "objective": d["objective"], "converged": d["converged"],
        "mm_iterations": len(d["iterations"]), "solve_ms": d["solve_ms"],
        "solver_ms": sum(it["solver_ms"] for it in d["iterations"]),
        "obstacles_in_reach": d["obstacles_in_reach"],
        "min_clearance_m": min(finite) if finite else None,
    }


def row(step: int, rec: dict) -> dict:
    """One solve record flattened to the columns of the DataFrame. Every record has its brief
    (status, times, iterations, objective, smallest clearance); the plan itself is in the
    records that keep their outcome (`plan_kept`), and `sum_rate` is NaN in the others."""
    brief = _brief(rec)
    status = brief["status"]
    plan = rec["outcome"]["plan"] if rec.get("outcome") else None
    state = rec["state"]
    r = {
        "step": step,
        "plan_sequence": rec["plan_sequence"],
        "time_s": rec["stamp_ns"] * 1e-9,
        "config_version": rec["config_version"],
        "status": status["status"],
        "reason": status.get("reason", ""),
        "solve_ms": brief["solve_ms"],
        "solver_ms": brief["solver_ms"],
        "mm_iterations": brief["mm_iterations"],
        "repair_rounds": brief.get("repair_rounds", 0),  # absent while zero
        "converged": brief["converged"],
        "seed": brief["seed"],
        "obstacles": len(rec["obstacles"]),
        "obstacles_in_reach": brief["obstacles_in_reach"],
        "min_clearance_m": _min_clearance(rec, brief),
        "plan_kept": plan is not None,
        "sum_rate": sum(sum(r) for r in plan["rates"]) / max(1, len(plan["clearance"])) if plan else math.nan,
        "x": state["pose"][0] if state else math.nan,
        "y": state["pose"][1] if state else math.nan,
        "theta": state["pose"][2] if state else math.nan,
    }
    r.update({f"objective_{t}": brief["objective"].get(t, 0.0) for t in TERMS})
    return r


def load(path: str) -> pd.DataFrame:
    """One row per solve record: solve time, MM iterations, status, each objective term, the
    smallest clearance of the plan, ... (`row`)."""
    frame = pd.DataFrame([row(i, rec) for i, rec in enumerate(solve_messages(path))])
    if not frame.empty:
        frame["status"] = frame["status"].astype("category")
        frame["time_s"] -= frame["time_s"].iloc[0]
    return frame


def summary(frame: pd.DataFrame) -> str:
    """A few lines: the counts per status, solve time and MM iterations, clearance, objective."""
    if frame.empty:
        return "no solve records"
    t = frame["solve_ms"]
    planned = frame[frame["mm_iterations"] > 0]
    lines = [
        f"solves: {len(frame)} over {frame['time_s'].iloc[-1]:.1f} s, "
        + ", ".join(f"{s} {n}" for s, n in frame["status"].value_counts().items() if n),
        f"solve time ms: mean {t.mean():.2f}, median {t.median():.2f}, p95 {t.quantile(0.95):.2f}, max {t.max():.2f}",
    ]
    if not planned.empty:
        it = planned["mm_iterations"]
        finite = planned["min_clearance_m"].replace(math.inf, math.nan).dropna()
        lines.append(f"MM iterations: mean {it.mean():.2f}, max {it.max()}; converged {planned['converged'].mean():.0%}")
        if not finite.empty:
            lines.append(f"min clearance m: {finite.min():.3f} (median over solves {finite.median():.3f})")
        terms = ", ".join(f"{t} {planned[f'objective_{t}'].mean():.4g}" for t in TERMS)
        lines.append(f"objective (mean): {terms}")
    return "\n".join(lines)


def plot(frame: pd.DataFrame, out: str) -> None:
    """Solve time against step, one colour per status."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4), dpi=100)
    ax.plot(frame["step"], frame["solve_ms"], color="0.75", linewidth=1, zorder=1)
    for status, group in frame.groupby("status", observed=True):
        ax.scatter(group["step"], group["solve_ms"], s=10, label=str(status), zorder=2)
    ax.set_xlabel("step (solve record)")
    ax.set_ylabel("solve time (ms)")
    ax.set_title("cldnav: solve time per step")
    ax.legend(loc="upper right")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("trace", help="an MCAP trace written by cldnav (daemon --trace, sim --trace, demo)")
    parser.add_argument("--plot", metavar="PNG", help="write solve time against step to this file")
    parser.add_argument("--csv", metavar="CSV", help="write the DataFrame to this file")
    args = parser.parse_args(argv)
    try:
        frame = load(args.trace)
    except OSError as e:
        print(f"error: cannot read {args.trace}: {e}", file=sys.stderr)
        return 2
    except McapError as e:
        print(f"error: {args.trace} is not an MCAP file cldnav wrote: {e}", file=sys.stderr)
        return 2
    print(summary(frame))
    if args.csv:
        frame.to_csv(args.csv, index=False)
        print(f"wrote {args.csv}")
    if args.plot:
        if frame.empty:
            print("error: nothing to plot", file=sys.stderr)
            return 2
        plot(frame, args.plot)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
