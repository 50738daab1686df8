"""Atomic file writes (temp file in the same folder + rename) and result reading."""
from __future__ import annotations

import csv
import json
import os
import tempfile
from pathlib import Path

#: mode of a new file before the umask (what open() uses); mkstemp's 0600 is replaced by it
NEW_FILE_MODE = 0o666
#: prefix of the directory made and removed at once to prove an output place writable
PROBE_PREFIX = ".slipcast-probe-"


def current_umask() -> int:
    """The process's umask, read without changing it (os.umask can only be read by setting
    it, which would race with threads creating files)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def atomic_write_text(path, text: str):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".", suffix=".tmp")
    try:
        # mkstemp makes the file 0600; results must honour the umask like every other file
        os.fchmod(fd, NEW_FILE_MODE & ~current_umask())
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_json(path, data):
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def atomic_write_csv(path, columns: list[str], rows):
    """Write rows (sequences in column order) as CSV atomically."""
    import io as _io
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([repr(float(x)) if isinstance(x, float) else x for x in r])
    atomic_write_text(path, buf.getvalue())


def atomic_save_figure(fig, path, **kw):
    path = Path(path)
    tmp = path.with_name("." + path.name + ".tmp.png")
    fig.savefig(tmp, **kw)
    os.replace(tmp, path)


def read_json(path):
    return json.loads(Path(path).read_text())


def read_input_text(path, what="file"):
    """The text of an input file, or a one-line SpecError naming it: missing, a directory,
    unreadable, or not UTF-8 (a leading byte-order mark is dropped)."""
    from .errors import SpecError
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise SpecError(f"{path}: {what} not found") from None
    except IsADirectoryError:
        raise SpecError(f"{path}: is a directory, not a {what}") from None
    except PermissionError:
        raise SpecError(f"{path}: {what} cannot be read (permission denied)") from None
    except OSError as exc:
        raise SpecError(f"{path}: {what} cannot be read ({exc.strerror or exc})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SpecError(f"{path}: {what} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                        f"{exc.start})") from None


def _no_constant(name):
    raise ValueError(name)


def load_json_file(path, what="file"):
    """Parse a JSON input file; a missing, unreadable or malformed file is a one-line SpecError.
    NaN and Infinity (which Python's json accepts) are refused: they are not JSON numbers."""
    from .errors import SpecError
    path = Path(path)
    text = read_input_text(path, what)
    try:
        return json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise SpecError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    except ValueError as exc:
        raise SpecError(f"{path}: not valid JSON ({exc} is not a JSON number)") from None
    except RecursionError:
        raise SpecError(f"{path}: not valid JSON (nested too deeply)") from None


def read_csv_rows(path, what="CSV file", comments=False):
    """(headings, [(line number, {heading: cell})]) of a CSV input file, every cell stripped.

    One-line SpecErrors naming the file for what csv.DictReader lets through: no heading
    line, an empty or duplicate heading, a row with more or fewer cells than headings
    (DictReader fills None or a None key, which later code trips over).  Blank lines are
    skipped, and ``#`` comment lines when *comments*; line numbers are the file's own."""
    from .errors import SpecError
    path = Path(path)
    text = read_input_text(path, what)
    heads, rows = None, []
    for n, raw in enumerate(text.splitlines(), start=1):     # one record per line (no quoted newlines)
        if not raw.strip() or (comments and raw.lstrip().startswith("#")):
            continue
        cells = [c.strip() for c in next(csv.reader([raw]))]
        if heads is None:
            heads = cells
            if any(not name for name in heads):
                raise SpecError(f"{path}: line {n}: empty column heading")
            dup = sorted({name for name in heads if heads.count(name) > 1})
            if dup:
                raise SpecError(f"{path}: line {n}: duplicate column '{dup[0]}'")
            continue
        if len(cells) != len(heads):
            raise SpecError(f"{path}: line {n}: {len(cells)} values for {len(heads)} columns")
        rows.append((n, dict(zip(heads, cells))))
    if heads is None:
        raise SpecError(f"{path}: empty {what} (no heading line)")
    return heads, rows


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _probe_writable(where: Path, option, path):
    """Prove *where* (an existing directory) writable by making and removing a directory in
    it: os.access says yes to root even on a read-only place such as /proc or /sys."""
    from .errors import SpecError
    if not os.access(where, os.W_OK | os.X_OK):
        raise SpecError(f"{option} {path}: {where} is not writable")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=PROBE_PREFIX, dir=where))
    except OSError as exc:
        raise SpecError(f"{option} {path}: cannot write in {where} ({exc.strerror or exc})") from None


def check_output_dir(path, option="--out"):
    """Refuse, before any work, an output folder that could not be written: an existing
    file, a path through a file, a read-only or unwritable place.  Nothing is created."""
    from .errors import SpecError
    p = Path(path)
    if not str(path).strip():
        raise SpecError(f"{option}: empty path")
    if p.exists() and not p.is_dir():
        raise SpecError(f"{option} {path}: exists and is not a directory")
    anc = _nearest_existing(p)
    if not anc.is_dir():
        raise SpecError(f"{option} {path}: {anc} is not a directory")
    _probe_writable(anc, option, path)
    return p


def check_output_file(path, option):
    """Refuse, before any work, an output file that could not be written (an existing
    directory, a path through a file, an unwritable place).  Nothing is created."""
    from .errors import SpecError
    p = Path(path)
    if not str(path).strip():
        raise SpecError(f"{option}: empty path")
    if p.is_dir():
        raise SpecError(f"{option} {path}: is a directory, not a file")
    if p.exists() and not os.access(p, os.W_OK):
        raise SpecError(f"{option} {path}: exists and is not writable")
    anc = _nearest_existing(p.parent)
    if not anc.is_dir():
        raise SpecError(f"{option} {path}: {anc} is not a directory")
    _probe_writable(anc, option, path)
    return p


def parse_number(text, path, line, column):
    """A finite float from a table cell, or a one-line SpecError naming file, line and column."""
    import math
    from .errors import SpecError
    try:
        x = float(text)
    except ValueError:
        raise SpecError(f"{path}: line {line}: column '{column}' is not a number ({text!r})") from None
    if not math.isfinite(x):
        raise SpecError(f"{path}: line {line}: column '{column}' is NaN or infinite")
    return x
