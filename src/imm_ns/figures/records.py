"""CSV records: atomic write, read back, and the golden-file comparison.

A record is a CSV file whose first lines are ``#`` comments (the package
version, the figure and a JSON line of metadata: parameters per column),
then a header of column names and rows written with ``%.17g``.
"""
from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from imm_ns import __version__
from imm_ns.errors import InputError, OutputError

RTOL = 1e-9
ATOL = 1e-13


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path, data):
    """Write ``data`` (str or bytes) to ``path`` via a temporary file and a rename.

    The file gets the usual permissions (0666 less the umask), not mkstemp's 0600. A failure is an
    :class:`~imm_ns.errors.OutputError` naming ``path`` (never the temporary file).
    """
    write_all([(path, data)])


def _failed(path, exc):
    return OutputError(f"{path}: cannot write ({exc.strerror or exc})")


STALE_UNOWNED_S = 3600.0          # a temporary file of an older version (no PID in its name) this old is stale


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (OSError, OverflowError, ValueError):     # exists but not ours, or not a PID at all: keep it
        return True
    return True


def _host():
    """This machine's tag in temporary-file names: the host name's letters, digits and '-'."""
    import re
    import socket
    return re.sub(r"[^A-Za-z0-9-]", "", socket.gethostname())[:40] or "host"


def clean_stale(path):
    """Remove the temporary files of ``path`` (``.<name>.<host>-<pid>.<random>.tmp``) left by processes
    of this host that no longer run (a SIGKILL between staging and renaming). Files of other hosts
    (a shared folder) and anything not of that exact shape are left alone, except this package's
    older PID-less temporaries (``.<name>.<8 random characters>.tmp``) over an hour old.
    Returns the number removed."""
    import re
    import time
    path = Path(path)
    host = _host()
    ours = re.compile(rf"^\.{re.escape(path.name)}\.([A-Za-z0-9-]+)-(\d{{1,10}})\.[a-z0-9_]{{8}}\.tmp$")
    legacy = re.compile(rf"^\.{re.escape(path.name)}\.[a-z0-9_]{{8}}\.tmp$")
    removed = 0
    try:
        candidates = list(path.parent.glob(f".{path.name}.*.tmp"))
    except OSError:
        return 0
    for f in candidates:
        try:
            m = ours.match(f.name)
            if m:
                stale = m.group(1) == host and int(m.group(2)) != os.getpid() and not _alive(int(m.group(2)))
            else:
                stale = bool(legacy.match(f.name)) and time.time() - f.stat().st_mtime > STALE_UNOWNED_S
            if stale:
                f.unlink()
                removed += 1
        except OSError:
            pass
    return removed


def temp_for(path):
    """A new temporary file next to ``path``, named for :func:`clean_stale`: (fd, name)."""
    path = Path(path)
    clean_stale(path)
    return tempfile.mkstemp(prefix=f".{path.name}.{_host()}-{os.getpid()}.", suffix=".tmp", dir=path.parent)


def write_all(items):
    """Write every ``(path, data)`` of ``items``, all or nothing as far as the file system allows.

    Each is first written in full to a temporary file next to its target; only when all are written
    are they renamed into place, so a full disk, a missing permission or a folder in the way leaves
    no output (and no folder this call created). Errors are :class:`~imm_ns.errors.OutputError`
    naming the target.
    """
    items = [(Path(p), d) for p, d in items]
    staged, made = [], []
    try:
        for path, data in items:
            if path.is_dir():
                raise OutputError(f"{path}: cannot write: a folder of that name is in the way; allowed: a file path")
            missing = [d for d in (path.parent, *path.parent.parents) if not d.exists()][::-1]
            for folder in missing:
                try:
                    folder.mkdir()
                except FileExistsError:
                    continue
                except OSError as exc:
                    raise OutputError(f"{path}: cannot write (cannot create folder {folder}: "
                                      f"{exc.strerror or exc})") from None
                made.append(folder)
            try:
                fd, tmp = temp_for(path)      # named with our PID: a kill before the rename is cleaned up later
            except OSError as exc:
                raise _failed(path, exc) from None
            staged.append((tmp, path))
            try:
                with os.fdopen(fd, "wb" if isinstance(data, bytes) else "w",
                               **({} if isinstance(data, bytes) else {"encoding": "utf-8", "newline": ""})) as fh:
                    fh.write(data)
                os.chmod(tmp, 0o666 & ~_umask())
            except OSError as exc:
                raise _failed(path, exc) from None
        for k, (tmp, path) in enumerate(staged):
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise _failed(path, exc) from None
            staged[k] = (None, path)
    except BaseException:
        for tmp, _ in staged:
            if tmp is not None and os.path.exists(tmp):
                os.unlink(tmp)
        if all(tmp is not None for tmp, _ in staged):        # nothing renamed: remove the folders made
            for folder in reversed(made):
                try:
                    folder.rmdir()
                except OSError:
                    pass
        raise


def format_csv(columns, meta):
    """The text of a record: comment lines, header, rows at full precision."""
    buf = io.StringIO()
    buf.write(f"# imm-ns {__version__}\n")
    buf.write(f"# figure: {meta.get('figure', '')}\n")
    buf.write("# meta: " + json.dumps(meta, sort_keys=True) + "\n")
    names = list(columns)
    buf.write(",".join(names) + "\n")
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    for row in data:
        buf.write(",".join("%.17g" % (v + 0.0) for v in row) + "\n")          # + 0.0: no "-0"
    return buf.getvalue()


def write_csv(path, columns, meta):
    atomic_write(path, format_csv(columns, meta))


def read_csv(path):
    """Read a record back: (columns as float arrays, meta dict)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    return parse_csv(text, path)


def parse_csv(text, path="<record>"):
    """Parse the text of a record (see :func:`format_csv`)."""
    lines = text.splitlines()
    meta = {}
    body = []
    for line in lines:
        if line.startswith("# meta: "):
            meta = json.loads(line[len("# meta: "):])
        elif not line.startswith("#"):
            body.append(line)
    rows = list(csv.reader(body))
    if not rows:
        raise InputError(f"{path}: no header row")
    header, values = rows[0], rows[1:]
    data = np.array([[float(v) for v in r] for r in values], dtype=float).reshape(len(values), len(header))
    return {name: data[:, k] for k, name in enumerate(header)}, meta


@dataclass
class Mismatch:
    file: str
    column: str
    alpha: float
    expected: float
    got: float

    @property
    def rel(self):
        if np.isnan(self.expected) or np.isnan(self.got) or np.isinf(self.expected):
            return np.inf
        return abs(self.got - self.expected) / max(abs(self.expected), ATOL)

    xname: str = "alpha"                 # the record's first column: alpha, or xi_ratio (Figs. 7-8)

    def __str__(self):
        return (f"{self.file}: column {self.column}, {self.xname} = {self.alpha:.6g}: expected {self.expected:.17g}, "
                f"got {self.got:.17g}, relative error {self.rel:.3g}")


def column_atol(meta):
    """{column stem: absolute tolerance} of the columns whose metadata declare one (``"atol"``): the
    integrated trajectories of Fig. 7, reproducible only to the integrator's accuracy, not to rounding."""
    return {stem: float(m["atol"]) for stem, m in (meta.get("columns") or {}).items()
            if isinstance(m, dict) and isinstance(m.get("atol"), (int, float))}


def compare(name, golden, new, rtol=RTOL, atol=ATOL, atol_of=None):
    """Mismatches between two records (dicts of columns), worst first; structural ones as strings.
    ``atol_of``: {column stem: absolute tolerance} (:func:`column_atol`) for the columns ``stem`` or
    ``stem_*``, used where it is larger than ``atol``."""
    problems = []
    if list(golden) != list(new):
        missing = [c for c in golden if c not in new]
        extra = [c for c in new if c not in golden]
        problems.append(f"{name}: columns differ: missing {missing}, unexpected {extra}")
        return problems
    xname = next(iter(golden))                          # alpha (Figs. 1-6) or xi_ratio (Figs. 7-8)
    if len(golden[xname]) != len(new[xname]):
        return [f"{name}: {len(golden[xname])} rows expected, got {len(new[xname])}"]
    alpha = golden[xname]
    bad = []
    stems = sorted((atol_of or {}).items(), key=lambda kv: -len(kv[0]))
    for col in golden:
        e, g = golden[col], new[col]
        tol = max([atol] + [t for stem, t in stems if col == stem or col.startswith(stem + "_")][:1])
        same_nan = np.isnan(e) & np.isnan(g)
        same_inf = np.isinf(e) & (e == g)
        with np.errstate(invalid="ignore"):
            ok = same_nan | same_inf | (np.abs(g - e) <= tol + rtol * np.abs(e))
        for k in np.flatnonzero(~ok):
            bad.append(Mismatch(name, col, float(alpha[k]), float(e[k]), float(g[k]), xname))
    bad.sort(key=lambda m: -m.rel)
    return bad
