"""``python -m gouge``: the command line (gouge.cli)."""
import sys

from gouge.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
