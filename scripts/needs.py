"""One line naming a missing Python module and how to get it, instead of a traceback.

The report scripts run with whichever python3 is first on PATH (their #!/usr/bin/env python3).
That may be an interpreter without matplotlib (a virtual environment, pyenv); Debian's
/usr/bin/python3 gets it from scripts/setup.sh (python3-matplotlib).
"""

import importlib
import os
import sys

DEBIAN_PYTHON = "/usr/bin/python3"


def missing_module_line(program, module, debian_package):
    """The error line for `module` missing from this interpreter."""
    hint = f"apt install {debian_package} (Debian) or pip install {module.split('.')[0]}"
    here = os.path.realpath(sys.executable or "python3")
    if os.path.exists(DEBIAN_PYTHON) and os.path.realpath(DEBIAN_PYTHON) != here:
        hint += f", or run it with {DEBIAN_PYTHON} {program}"
    return f"{os.path.basename(program)}: error: needs the Python module {module}, which {sys.executable} lacks: {hint}"


def module(program, name, debian_package):
    """Imports `name`, or exits with status 1 and one line on stderr."""
    try:
        return importlib.import_module(name)
    except ImportError:
        print(missing_module_line(program, name, debian_package), file=sys.stderr)
        sys.exit(1)


def pyplot(program):
    """matplotlib.pyplot on the file-only Agg backend, or exit 1 with one line."""
    matplotlib = module(program, "matplotlib", "python3-matplotlib")
    matplotlib.use("Agg")
    return module(program, "matplotlib.pyplot", "python3-matplotlib")
