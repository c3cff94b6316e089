"""Golden files: regenerate every shipped figure's CSV and compare it with the committed one.

Shared by ``imm-ns check`` and ``tests/test_golden.py``. The golden files ship with the package
(``imm_ns/data/golden``, :data:`SHIPPED_GOLDEN`), so the check gives the same answer from any folder.
Regenerating them is only ever done on purpose, by
``imm-ns check --regenerate --golden src/imm_ns/data/golden`` (see README).
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from imm_ns.figures.kinds import evaluate
from imm_ns.figures.records import ATOL, RTOL, Mismatch, column_atol, compare, read_csv, write_csv
from imm_ns.figures.kinds import builtin_names, load_builtin

SHIPPED_GOLDEN = Path(__file__).resolve().parents[1] / "data" / "golden"
WORST = 5


@dataclass
class Report:
    checked: list = field(default_factory=list)
    problems: dict = field(default_factory=dict)     # figure -> list of Mismatch or str

    @property
    def ok(self):
        return not self.problems

    def text(self):
        lines = []
        for name in self.checked:
            probs = self.problems.get(name)
            if not probs:
                lines.append(f"ok    {name}")
                continue
            mism = [p for p in probs if isinstance(p, Mismatch)]
            lines.append(f"FAIL  {name}: {len(mism)} values outside tolerance" if mism else f"FAIL  {name}")
            lines += [f"      {p}" for p in probs[:WORST]]
        lines.append(f"{len(self.checked) - len(self.problems)} of {len(self.checked)} figures match the golden files")
        return "\n".join(lines)


def regenerate_all(folder, cache=None):
    """Write every shipped figure's CSV into ``folder`` (the deliberate golden update).

    DSMC series come from the shipped results or the cache only: checking never simulates.
    """
    paths = []
    for name in builtin_names():
        scene = load_builtin(name)
        columns, meta = evaluate(scene, sim="cache", cache=cache)
        path = Path(folder) / f"{scene.output}.csv"
        write_csv(path, columns, meta)
        paths.append(path)
    return paths


def check_all(golden, workdir=None, rtol=RTOL, atol=ATOL, cache=None):
    """Regenerate every figure into ``workdir`` (a temporary folder by default) and compare."""
    report = Report()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(workdir or tmp)
        for path in regenerate_all(work, cache):
            name = path.stem
            report.checked.append(name)
            gold = Path(golden) / path.name
            if not gold.is_file():
                report.problems[name] = [f"{gold}: golden file missing (imm-ns check --regenerate --golden DIR writes it)"]
                continue
            new, meta = read_csv(path)
            probs = compare(path.name, read_csv(gold)[0], new, rtol=rtol, atol=atol, atol_of=column_atol(meta))
            if probs:
                report.problems[name] = probs
    return report
