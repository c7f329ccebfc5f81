"""The ``groanlab`` command line: thin verbs over the Python API.

Each verb is one module in this package with ``HELP`` (one line), ``add_arguments(parser)``
and ``run(args) -> int``. :data:`VERBS` is the one list of verbs; ``--help`` is built from
it. Verb modules import the heavy parts of groanlab inside ``run`` so that
``groanlab --help`` answers at once.

Exit codes: 0 success (or validation passed), 1 validation failed, 2 bad input or usage
(a one-line ``error: ...`` on stderr), 3 an internal error (a bug: please report it).
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import resource  # imported here: an out-of-memory handler cannot map a module
import sys
import warnings
from typing import NoReturn

#: Verb name -> module in groanlab.cli. Order is the order of ``--help``.
VERBS: dict[str, str] = {
    "demo": "demo",
    "inspect": "inspect_cmd",
    "analyze": "analyze",
    "simulate": "simulate",
    "models": "models",
    "validate": "validate",
    "fit": "fit",
    "view": "view",
    "stability": "stability",
    "bifurcation": "bifurcation",
    "lyapunov": "lyapunov",
    "study": "study",
    "campaign": "campaign",
}

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2 (argparse prints usage too)
        from groanlab.cli.common import safe_text

        self.exit(EXIT_USAGE, f"error: {safe_text(self.prog)}: {safe_text(message)}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every available verb."""
    from groanlab import __version__

    parser = _Parser(prog="groanlab", description=(
        "Brake creep groan: read rig recordings, find stick-slip, simulate friction "
        "oscillators, validate models against measurements."))
    parser.add_argument("--version", action="version", version=f"groanlab {__version__}")
    sub = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)
    for verb, modname in VERBS.items():
        mod = importlib.import_module(f"groanlab.cli.{modname}")
        p = sub.add_parser(verb, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        flags = parameter_flags(p, mod)  # before the options every verb has
        p.add_argument("--json", action="store_true",
                       help="machine-readable JSON on stdout (snake_case keys, SI units)")
        p.add_argument("--force", action="store_true",
                       help="replace existing output files even if they are not "
                            "groanlab output")
        p.set_defaults(_run=mod.run, _flags=flags)
    return parser


def parameter_flags(parser: argparse.ArgumentParser, verb: object) -> dict[str, str]:
    """Library argument name -> this verb's flag, for the errors that name arguments.

    Every option's ``dest`` gives its longest flag (``t_from`` -> ``--from``); a verb
    module's ``PARAMETER_FLAGS`` adds the arguments named otherwise
    (``{"out_dir": "--report"}``).
    """
    flags = {a.dest: max(a.option_strings, key=len) for a in parser._actions
             if a.option_strings and a.dest != "help"}
    return {**flags, **getattr(verb, "PARAMETER_FLAGS", {})}


def _format_warning(message: Warning | str, category: type[Warning], filename: str,
                    lineno: int, line: str | None = None) -> str:
    return f"warning: {message}\n"


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"warning: {_one_line(message)}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``groanlab`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.verb is None:
        parser.print_help()
        return EXIT_USAGE
    warnings.formatwarning = _format_warning
    from groanlab._util import address_space
    from groanlab._util.atomic import FORCE_ENV, sigterm_unwinds
    from groanlab.errors import ForeignFileError, GroanlabError, GroanlabWarning, Terminated

    if args.force:  # an environment variable: worker processes inherit it
        os.environ[FORCE_ENV] = "1"

    try:
        address_space.adapt()  # under ulimit -v: an answer, not an abort (SIGABRT)
        with warnings.catch_warnings(), sigterm_unwinds():  # temporaries removed on SIGTERM
            # every warning about the input is shown, each time, as one 'warning:' line
            warnings.simplefilter("always", GroanlabWarning)
            warnings.showwarning = _show_warning
            code = args._run(args)
    except GroanlabError as exc:
        flags = {"force": "--force"} if isinstance(exc, ForeignFileError) else args._flags
        message = _one_line(exc, flags)
        if isinstance(exc, address_space.CompileLimitError):  # knows not what it ran for
            where = _named_input(args)
            message = message if where[:-2] in message else where + message
        print(f"error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("error: terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:
        return EXIT_OK
    except MemoryError as exc:  # numpy's, pyarrow's ArrowMemoryError: an input too large
        print(f"error: {_one_line(_out_of_memory(args, exc))}", file=sys.stderr)
        sys.unraisablehook = lambda _: None  # finalizers failing for want of memory
        return EXIT_USAGE
    except Exception as exc:  # a bug: no traceback for users unless asked
        if os.environ.get("GROANLAB_DEBUG"):
            raise
        print(f"error: internal error {type(exc).__name__}: {_one_line(exc)} "
              "(set GROANLAB_DEBUG=1 for a traceback)", file=sys.stderr)
        return EXIT_INTERNAL
    return EXIT_OK if code is None else int(code)


#: Argument names that hold the input of a verb, first found first.
_INPUT_ARGS = ("target", "path", "paths", "recording", "model", "spec")


def _named_input(args: argparse.Namespace) -> str:
    """``"INPUT: "`` for the verb's input (:data:`_INPUT_ARGS`), ``""`` when it has none."""
    given = next((getattr(args, name) for name in _INPUT_ARGS
                  if getattr(args, name, None) not in (None, [], "")), None)
    given = " ".join(map(str, given)) if isinstance(given, list | tuple) else given
    from groanlab.cli.common import safe_text

    return f"{safe_text(str(given))}: " if given else ""


def _out_of_memory(args: argparse.Namespace, exc: MemoryError) -> str:
    """One line naming the verb's input and the memory limit it ran into."""
    soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    limit = (f"the address-space limit of {soft / 1e9:.3g} GB (ulimit -v)"
             if soft != resource.RLIM_INFINITY else "the memory available")
    return (f"{_named_input(args)}{args.verb} ran out of memory ({type(exc).__name__}: "
            f"{exc}) within {limit}; the input is beyond the resource limits (a shorter window "
            "--from/--to, fewer channels, or more memory)")


def as_flags(exc: BaseException | str, flags: dict[str, str]) -> str:
    """The message of ``exc`` with the arguments it names (``exc.parameters``) written as
    the command line's flags."""
    text = str(exc)
    for name in getattr(exc, "parameters", ()):
        if name in flags:
            text = re.sub(rf"(?<![\w-]){re.escape(name)}(?!\w)", flags[name], text)
    return text


def _one_line(exc: BaseException | str, flags: dict[str, str] | None = None) -> str:
    """The message on one line, control characters escaped (as ``inspect`` prints names);
    with ``flags``, the arguments it names written as flags (:func:`as_flags`)."""
    from groanlab.cli.common import safe_text

    text = (as_flags(exc, flags) if flags else str(exc)).strip() or type(exc).__name__
    return safe_text(" ".join(text.split()))


if __name__ == "__main__":
    sys.exit(main())
