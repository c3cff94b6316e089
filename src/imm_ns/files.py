"""Writing files safely: atomic writes through uniquely named temporaries, all-or-nothing groups of
files, and the clean-up of a killed writer's temporaries. Used by every layer that writes (figure
records, the DSMC store and checkpoints, the accuracy study); it knows nothing about what is written."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from imm_ns.errors import OutputError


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
