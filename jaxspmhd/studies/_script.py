"""The command-line entry of a study script: bad input ends in one line naming it."""

from __future__ import annotations

import sys
from collections.abc import Callable

from jaxspmhd.core.errors import InputError


def run_script(main: Callable[[list[str] | None], int | None], name: str) -> int:
    """Call ``main()``; an :class:`InputError`, a ValueError from an option or an OSError (a
    missing or unreadable file) prints
    ``NAME: error: ...`` on stderr and returns 2, a finished study returns 0."""
    try:
        return int(main(None) or 0)
    except (InputError, ValueError, OSError) as err:
        print(f"{name}: error: {err}", file=sys.stderr)
        return 2
