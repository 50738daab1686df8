"""Atomic file writes (temp file in the same folder + rename) and result reading."""
from __future__ import annotations

import csv
import json
import os
import tempfile
from pathlib import Path


def atomic_write_text(path, text: str):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name + ".", suffix=".tmp")
    try:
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


def load_json_file(path, what="file"):
    """Parse a JSON input file; a missing or malformed file is a one-line SpecError."""
    from .errors import SpecError
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise SpecError(f"{path}: {what} not found") from None
    except json.JSONDecodeError as exc:
        raise SpecError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from None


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
