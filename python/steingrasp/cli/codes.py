"""Exit codes of every ``steingrasp`` command (also in ``steingrasp --help`` and the README)."""

from __future__ import annotations

#: Exit codes of every command (also in ``steingrasp --help`` and the README).
EXIT_OK = 0
#: Bad input (a malformed cloud, a missing file, a bad argument value) or a failed run.
EXIT_ERROR = 1
#: A usage error: an unknown option or a missing argument (argparse's own code).
EXIT_USAGE = 2
#: ``plan``: no grasp passed the strict collision check (with ``--strict`` nothing is written).
EXIT_NO_FREE_GRASP = 3
#: Interrupted (Ctrl-C).
EXIT_INTERRUPTED = 130
EXIT_CODES = f"""exit codes:
  {EXIT_OK}    success
  {EXIT_ERROR}    bad input (malformed or missing file, bad value) or a failed run
  {EXIT_USAGE}    usage error (unknown option, missing argument)
  {EXIT_NO_FREE_GRASP}    plan: no grasp passed the strict collision check
  {EXIT_INTERRUPTED}  interrupted"""
