"""The ``highlap`` command line: one subcommand per stage, and ``run`` for all.

Every subcommand takes ``--json`` and then prints exactly one JSON document on
stdout; logs and progress go to stderr. Exit status: 0 success, 1 a model or run
failure (with located diagnostics), 2 bad usage.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import traceback
from collections.abc import Sequence
from typing import Any

from highlap_mde import __version__
from highlap_mde.commands._common import Command, Log, Outcome, UsageError
from highlap_mde.errors import Diagnostic, HighlapError, terminal_lines

__all__ = ["main", "Outcome", "COMMANDS", "UsageError", "Log"]

#: the subcommands in the order of the help, each the module of highlap_mde.commands that
#: defines it: a command imports only its own module (``plan`` neither the simulator's
#: front end nor the code generator's)
_NAMES = ("validate", "plan", "classify", "decompose", "generate", "simulate", "run", "examples")


def _command(name: str) -> Command:
    command: Command = importlib.import_module(f"highlap_mde.commands.{name}").COMMAND
    return command


def _commands() -> list[Command]:
    return [_command(name) for name in _NAMES]


COMMANDS = _commands


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> Any:  # bad usage: exit 2 with the usage line
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


class _SubcommandParser(_Parser):
    """A subcommand's parser: it takes every argument after the subcommand's name, so an
    argument it does not know is its error, shown with its own usage (not the top level's)."""

    def parse_known_args(self, args: Any = None, namespace: Any = None) -> Any:
        parsed, extras = super().parse_known_args(args, namespace)
        if extras:
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        return parsed, extras


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand, or of the subcommand ``only`` alone (what ``main``
    needs once the command line names it)."""
    parser = _Parser(
        prog="highlap",
        description="From an assembly model to force-controlled robot programs (HighLAP). "
        "Each stage reads the previous stage's file; 'run' does all stages.",
    )
    parser.add_argument("--version", action="version", version=f"highlap-mde {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_SubcommandParser)
    for name, help_text, add_arguments, _ in (_commands() if only is None else [_command(only)]):
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
        p.add_argument("--debug", action="store_true", help="show a Python traceback on internal errors")
        add_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    words = list(sys.argv[1:] if argv is None else argv)
    only = words[0] if words and words[0] in _NAMES else None
    parser = build_parser(only)
    args = parser.parse_args(words)
    if not args.command:
        parser.print_help(sys.stderr)
        return 2
    handler = _command(args.command)[3]
    args.process_ends = argv is None  # the program itself (``highlap``, ``python -m highlap_mde.cli``)
    log = Log()
    try:
        outcome = handler(args, log)
    except HighlapError as exc:
        diagnostics = exc.as_diagnostics()
        outcome = Outcome(
            {"ok": False, "error": exc.message, "diagnostics": [d.as_dict() for d in diagnostics]},
            "\n".join(terminal_lines(diagnostics)),
            1,
        )
    except UsageError as exc:
        message = str(exc)
        outcome = Outcome({"ok": False, "error": message, "diagnostics": []},
                          f"highlap {args.command}: error: {message}", 2)
    except OSError as exc:  # a file the user named cannot be read or written: say which, no traceback
        where = exc.filename or "<input>"
        message = f"cannot use '{where}': {exc.strerror or exc}"
        diagnostic = Diagnostic(str(where), 0, "error", message + "; check the path and its permissions")
        outcome = Outcome({"ok": False, "error": message, "diagnostics": [diagnostic.as_dict()]},
                          str(diagnostic), 1)
    except KeyboardInterrupt:
        print("highlap: interrupted", file=sys.stderr)
        return 1
    except Exception as exc:  # an internal error: say so in one line, no traceback by default
        if getattr(args, "debug", False):
            traceback.print_exc()
        message = f"internal error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)"
        outcome = Outcome({"ok": False, "error": message, "diagnostics": []}, f"highlap: {message}", 1)
    if args.json:
        # every document says whether the command succeeded, first; a command's own "ok" wins
        document = {"ok": outcome.code == 0, **outcome.document}
        print(json.dumps(document, indent=2, sort_keys=False))
        if outcome.text and outcome.code:
            print(outcome.text, file=sys.stderr)
    elif outcome.text:
        stream = sys.stdout if outcome.code == 0 else sys.stderr
        print(outcome.text, file=stream)
    return outcome.code


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
