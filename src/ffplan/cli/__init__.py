"""The command line, ``ffplan`` (the console script runs :func:`main`).

:mod:`~ffplan.cli.app` holds the parser and the dispatch, :mod:`~ffplan.cli.commands` the
commands, :mod:`~ffplan.cli.support` the plumbing (one-line errors, number arguments,
signals). A command imports what it needs when it runs, so ``ffplan --help`` loads no
planning library.
"""

from ffplan.cli.app import main

__all__ = ["main"]
