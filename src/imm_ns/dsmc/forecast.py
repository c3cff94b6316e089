"""What a DSMC run will cost, before it starts: from the speed of the a2 event loop measured on this
machine by ``imm-ns accuracy`` (the fit SE = c/sqrt(collisions) and the seconds per collision, shipped
as ``data/accuracy_fit.json``), times each kind's collisions and its speed relative to the a2 loop."""
from __future__ import annotations

import json
import math
from pathlib import Path

FIT_FILE = Path(__file__).resolve().parents[1] / "data" / "accuracy_fit.json"
MAX_SECONDS = 86_400.0            # runs and sweeps forecast to take longer than a day are refused


def fits():
    return json.loads(FIT_FILE.read_text()) if FIT_FILE.is_file() else {}


def _nearest(model, particles, table):
    keys = [k for k in table if k.startswith(model + ",")]
    if not keys:
        return None
    return min(keys, key=lambda s: abs(math.log(int(s.split(",")[1]) / particles)))


def seconds_per_collision(model, particles, table=None):
    """Measured seconds per (accepted) collision of the exact scheme at the nearest N of the fit, or None."""
    table = fits() if table is None else table
    k = _nearest(model, particles, table)
    return None if k is None else table[k]["s_per_collision"]


def predict(model, particles, accuracy, table=None):
    """(collisions, seconds, fit key) expected for an a2 standard error ``accuracy`` from the study's fit
    SE = c/sqrt(collisions) of the nearest N, and never fewer than the minimum run (MIN_TAIL samples
    after a short relaxation, about N collisions each); None if no fit is known."""
    from imm_ns.dsmc.estimate import MIN_TAIL
    table = fits() if table is None else table
    k = _nearest(model, particles, table)
    if k is None:
        return None
    coll = max((table[k]["c"] / accuracy) ** 2, (MIN_TAIL + 5) * particles)
    return coll, coll * table[k]["s_per_collision"], k


def duration(s):
    """Seconds in words: '45 s', '3.2 min', '5.1 h', '2.3 days'."""
    if not math.isfinite(s):
        return "unknown"
    return (f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min" if s < 7200 else f"{s / 3600:.1f} h" if s < 172800
            else f"{s / 86400:.1f} days")
