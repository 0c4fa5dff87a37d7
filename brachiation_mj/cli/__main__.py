"""``python -m brachiation_mj.cli``: the same as ``brachiation-mj``.

The command line runs only when this module is run as a script: importing it (Sphinx's
autosummary and :func:`pkgutil.walk_packages` import every module of the package) parses
nothing and does not exit.
"""

import sys

from brachiation_mj.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
