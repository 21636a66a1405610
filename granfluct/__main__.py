"""``python -m granfluct ARGS``: the ``granfluct`` command."""
import sys

from workflow.cli import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
