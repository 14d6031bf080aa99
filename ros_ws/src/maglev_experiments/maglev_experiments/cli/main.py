"""``maglev``: the front of the toolkit's workflows. ``maglev --help``; every command has ``--help``.

Every error ends here as one line: ``maglev <command>: <message>`` on stderr, and with ``--json``
also ``{"error": <message>, "command": <command path>}`` on stdout. A user error (bad input:
:data:`USER_ERRORS`, argparse's usage errors) exits 2 (a :class:`CliError` subclass may set another
``exit_code``: 3 when a rig fault stopped the run, as for the node executables), a command that
ran and reports a failure exits 1 (its handler returns it), an unexpected exception exits 70
(sysexits' EX_SOFTWARE) as ``internal error: <Type>: ...``, Ctrl-C during a computation exits 130.
``MAGLEV_DEBUG=1`` re-raises instead, for the traceback. SIGINT / SIGTERM are handled by
:mod:`maglev_plant.process`: a long computation is interrupted, a ROS graph of this process stops
cleanly and returns what ran, and the process is gone within 2 s in any case.
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from maglev_experiments import __version__
from maglev_experiments.cli.commands import COMMANDS
from maglev_experiments.cli.common import CliError, one_line
from maglev_experiments.progress import progress_policy
from maglev_plant import process

#: Bad input, reported as one line with exit status 2: these builtins, and the packages' error bases
#: as ``(module, class)`` (a class whose module was never imported cannot have been raised, so they
#: are looked up in ``sys.modules`` and nothing is imported on the error path).
USER_ERRORS: tuple[type[BaseException], ...] = (CliError, ValueError, OSError)
PACKAGE_ERRORS = (
    ("maglev_plant.errors", "MaglevPlantError"),
    ("maglev_control.errors", "MaglevControlError"),
    ("maglev_control.robust.errors", "RobustError"),
    ("maglev_experiments.errors", "ExperimentError"),  # GraphError, ParamClientError
    ("maglev_experiments.bags.errors", "BagError"),
    ("maglev_experiments.analysis.errors", "AnalysisError"),
    ("maglev_experiments.simulation.orbits.errors", "OrbitsError"),
    ("maglev_experiments.simulation.trials.errors", "TrialsError"),
)
EXIT_USAGE = 2
EXIT_INTERNAL = 70
EXIT_INTERRUPTED = 130


class UsageError(Exception):
    """argparse refused the command line (raised by :meth:`ArgumentParser.error`)."""

    def __init__(self, prog: str, message: str) -> None:
        self.prog = prog
        super().__init__(message)


class ArgumentParser(argparse.ArgumentParser):
    """argparse, whose usage errors reach :func:`main` as :class:`UsageError` instead of exiting."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(self.prog, message)


def build_parser(command: str | None = None) -> ArgumentParser:
    """The ``maglev`` parser: every command complete (``command`` None), or only ``command`` complete
    and the others listed by name and help (what ``_main`` builds: nothing else is imported)."""
    parser = ArgumentParser(
        prog="maglev",
        description="ROS 2 toolkit for magnetic levitation rigs: bring up plant and controller, switch laws, "
        "linearise, run experiments, analyse and play bags, watch it live in Foxglove, compute periodic orbits, "
        "design robust controllers, "
        "run randomised trials, reproduce the papers.",
    )
    parser.add_argument("--version", action="version", version=f"maglev {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    chosen = list(dict.fromkeys(e.module for e in COMMANDS.values())) if command is None else (
        [COMMANDS[command].module] if command in COMMANDS else [])
    for module in chosen:
        importlib.import_module(module).add_parser(subparsers)
    for name, entry in COMMANDS.items():
        if name not in subparsers.choices:  # listed with its help; its module is not imported
            subparsers.add_parser(name, help=entry.help)
    _name_commands(parser, [])
    return parser


def command_of(argv: Sequence[str]) -> str | None:
    """The command ``argv`` names (its first word that is not an option: the top level has no option
    that takes a value), or None."""
    return next((arg for arg in argv if not arg.startswith("-")), None)


def _name_commands(parser: argparse.ArgumentParser, path: list[str]) -> None:
    """Give every (sub)command parser a ``command_path`` default: ``"bag analyze"``."""
    for action in parser._actions:  # argparse has no public API to walk its sub-parsers
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                sub.set_defaults(command_path=" ".join([*path, name]))
                _name_commands(sub, [*path, name])


def wants_json(argv: Sequence[str]) -> bool:
    """Whether ``--json`` (or an unambiguous abbreviation of it) is among the options of ``argv``."""
    for arg in argv:
        if arg == "--":
            return False
        if arg.startswith("--js") and "--json".startswith(arg):
            return True
    return False


def is_user_error(exc: BaseException) -> bool:
    """Bad input (reported as one line, exit 2) rather than a fault of the program."""
    if isinstance(exc, io.UnsupportedOperation):  # an OSError and a ValueError, but never the user's
        return False
    if isinstance(exc, USER_ERRORS):
        return True
    for module_name, class_name in PACKAGE_ERRORS:
        module = sys.modules.get(module_name)
        if module is not None and isinstance(exc, getattr(module, class_name)):
            return True
    return False


def message_of(exc: BaseException) -> str:
    """The exception's message on one line (an OSError with its path; the type when it has none)."""
    if isinstance(exc, OSError) and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    else:
        text = str(exc)
    return one_line(text) or type(exc).__name__


def report(command: str, message: str, *, as_json: bool) -> None:
    """``maglev <command>: <message>`` on stderr; with ``as_json`` the error object on stdout too."""
    top = command.split(" ", 1)[0]
    print(f"maglev{' ' + top if top else ''}: {message}", file=sys.stderr)
    if as_json:
        json.dump({"error": message, "command": command}, sys.stdout)
        sys.stdout.write("\n")
    sys.stderr.flush()
    sys.stdout.flush()


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's final flush does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # not a real file (captured in tests)
        pass


def _debug() -> bool:
    return os.environ.get("MAGLEV_DEBUG", "") not in ("", "0")


def main(argv: Sequence[str] | None = None) -> int:
    if argv is None:  # the maglev process itself (not a test calling main): bounded stop on signals
        stop = process.install(raise_in_main=True, label="maglev")
        code = _main(sys.argv[1:])
        if stop.requested:  # skip interpreter finalisation (0.4-0.9 s here): the deadline is 2 s
            process.exit_now(code)
        return code
    return _main(list(argv))


def complete() -> None:
    """Shell completion (argcomplete; ``eval "$(register-python-argcomplete maglev)"``): when the shell
    asks (``_ARGCOMPLETE`` set), build the parser of the command being typed only, as a run does, so a
    completion imports one command's module; argcomplete prints the choices and exits the process."""
    if "_ARGCOMPLETE" not in os.environ:
        return
    import shlex

    import argcomplete

    line = os.environ.get("COMP_LINE", "")[: int(os.environ.get("COMP_POINT", "0") or 0) or None]
    try:
        words = shlex.split(line)[1:]
    except ValueError:  # an unclosed quote: complete the command names
        words = []
    typed = command_of(words[:-1] if words and not line.endswith(" ") else words)
    argcomplete.autocomplete(build_parser(typed))


def _main(argv: list[str]) -> int:
    complete()
    as_json = wants_json(argv)
    command = command_of(argv) or ""
    try:
        parser = build_parser(command)
        try:
            args = parser.parse_args(argv)
        except UsageError as exc:
            path = exc.prog.removeprefix("maglev").strip()
            hint = f" (see 'maglev {path} --help')" if path else " (see 'maglev --help')"
            report(path, str(exc).removeprefix("argument ") + hint, as_json=as_json)
            return EXIT_USAGE
        command = getattr(args, "command_path", "")
        handler = getattr(args, "handler", None)
        if handler is None:
            parser.print_help(sys.stderr)
            return EXIT_USAGE
        # --json: a script reads stdout and stderr stays quiet; --progress draws bars even into a file
        policy = True if getattr(args, "progress", False) else (False if as_json else None)
        with progress_policy(policy):
            return int(handler(args) or 0)
    except KeyboardInterrupt:
        report(command, "interrupted", as_json=as_json)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader went away (``maglev ... | head``): nothing left to tell it
        _silence_stdout()
        return 1
    except Exception as exc:
        if _debug():
            raise
        if is_user_error(exc):
            report(command, message_of(exc), as_json=as_json)
            return int(getattr(exc, "exit_code", EXIT_USAGE))
        report(command, f"internal error: {type(exc).__name__}: {message_of(exc)} "
               "(set MAGLEV_DEBUG=1 for the traceback)", as_json=as_json)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
