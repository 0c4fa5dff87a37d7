"""``python -m brachiation_mj.cli.glcheck``: exit 0 silently if offscreen rendering works.

Otherwise print the one documented message (which Debian packages to install) to stderr
and exit 1. ``make demo`` runs this first. This is a render: it loads the backend that
``MUJOCO_GL`` names (``egl`` when unset) and makes a 16x16 context.
"""

from __future__ import annotations

import sys


def main() -> int:
    """Return 0 if offscreen rendering works here (:func:`brachiation_mj.gl_backend.require_backend`);
    else print the one documented message to stderr and return 1."""
    from brachiation_mj import gl_backend
    from brachiation_mj.errors import RenderBackendError

    try:
        gl_backend.require_backend()
    except RenderBackendError as exc:
        print(f"brachiation_mj.cli.glcheck: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
