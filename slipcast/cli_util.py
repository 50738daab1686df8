"""Shared CLI plumbing: one-line errors and non-zero exits, never a traceback."""
import argparse
import signal
import sys

from .errors import SlipcastError


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def _one_line(exc):
    return " ".join(str(exc).split()) or type(exc).__name__


def _count_at_least(text, low):
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer (got {text!r})") from None
    if n < low:
        raise argparse.ArgumentTypeError(f"must be >= {low} (got {n})")
    return n


def count_at_least_one(text):
    """argparse type of a count such as --seeds: an int >= 1 (the parser names the option)."""
    return _count_at_least(text, 1)


def count_at_least_zero(text):
    """argparse type of a count that may be 0 (e.g. --scatter-seeds): an int >= 0."""
    return _count_at_least(text, 0)


def finite_float(text):
    """argparse type of a number: finite (NaN and infinities are refused by name)."""
    import math
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number (got {text!r})") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"must be finite (got {text!r})")
    return x


def require_option(cond, option, message):
    """Raise a one-line SpecError naming the command-line *option* unless *cond* holds."""
    from .errors import SpecError
    if not cond:
        raise SpecError(f"{option} {message}")


def check_outputs(out, option="--out"):
    """Before any run: the output folder *out* and the runs root (SLIPCAST_RUNS, where every
    run directory goes) can be written (slipcast.io.check_output_dir); returns out as a Path."""
    from .io import check_output_dir
    from .results import runs_root
    check_output_dir(runs_root(), "SLIPCAST_RUNS (the runs root)")
    return check_output_dir(out, option) if out is not None else None


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised in the main thread like Ctrl-C: every CLI stops its YADE
    children the same way for all three (the launcher asks each to checkpoint and exit)."""


#: the signals that stop a CLI like SIGINT does
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


def _raise_terminated(signum, _frame):
    raise Terminated(f"signal {signal.Signals(signum).name}")


def install_stop_signals():
    for sig in STOP_SIGNALS:
        signal.signal(sig, _raise_terminated)


def main_guard(fn, prog):
    def wrapped(argv=None):
        install_stop_signals()
        try:
            return fn(argv) or 0
        except SlipcastError as exc:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            return 2
        except UnicodeError as exc:          # a file read as text that is not (loaders name it first)
            print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
            return 2
        except OSError as exc:               # a file or folder the command could not use
            where = f"{exc.filename}: " if exc.filename else ""
            print(f"{prog}: error: {where}{exc.strerror or _one_line(exc)}", file=sys.stderr)
            return 2
        except Terminated as exc:
            print(f"{prog}: stopped by {exc}; re-run the same command to resume", file=sys.stderr)
            return 143
        except KeyboardInterrupt:
            print(f"{prog}: interrupted", file=sys.stderr)
            return 130
    return wrapped


def publish(src_dir, out_dir, names):
    """Copy result files of a cached run into *out_dir* atomically (file by file)."""
    import shutil
    from pathlib import Path
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for n in names:
        p = Path(src_dir) / n
        if p.is_file():
            tmp = out / f".{n}.tmp"
            shutil.copyfile(p, tmp)
            tmp.replace(out / n)
