"""Entry point executed by slipcast's launcher in a YADE module-mode process.

    python3 yade_scripts/run.py KIND RUN_DIR

A file (not ``-m``) so the launcher's command line names the script it runs; all of it is
slipcast.yade.entry.
"""
import sys

if __name__ == "__main__":
    from slipcast.yade.entry import main
    sys.exit(main(sys.argv[1:]))
