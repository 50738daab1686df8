"""Shared CLI plumbing: one-line errors and non-zero exits, never a traceback."""
import argparse
import sys

from .errors import SlipcastError


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def count_at_least_one(text):
    """argparse type of a count such as --seeds: an int >= 1 (the parser names the option)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer (got {text!r})") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1 (got {n})")
    return n


def main_guard(fn, prog):
    def wrapped(argv=None):
        try:
            return fn(argv) or 0
        except SlipcastError as exc:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            return 2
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
