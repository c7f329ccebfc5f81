"""Errors and warnings that groanlab reports to users.

Every problem with a user's input (a file, a channel, a parameter, a spec) is raised as
:class:`GroanlabError` with a one-line message that names the culprit; the command line
prints it as ``error: <message>`` and exits with code 2. Recoveries (a truncated file
read up to the damage, a gap reported) are announced with :class:`RecoveryWarning` or
:class:`DataQualityWarning`, whose messages say what was lost or what is suspicious.
"""

from __future__ import annotations

from collections.abc import Sequence


class GroanlabError(Exception):
    """Bad input or usage: a one-line, user-facing message (exit code 2).

    Parameters
    ----------
    *args
        The message (and any further arguments, as for ``Exception``).
    parameters : sequence of str
        Names of the library arguments the message names as written (``"t_from"``,
        ``"fit"``, ``"out_dir"``); the command line writes its flags in their place.
    """

    def __init__(self, *args: object, parameters: Sequence[str] = ()) -> None:
        super().__init__(*args)
        self.parameters = tuple(parameters)


class ChannelError(GroanlabError, KeyError):
    """A requested channel, role or field does not exist."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class FormatError(GroanlabError):
    """A file is not what its suffix or content claims, or is damaged beyond recovery."""


class ResourceLimitError(GroanlabError):
    """An input would cost more than a resource budget allows (decoded bytes, samples):
    refused before the memory is allocated; the message names the input and the limit."""


class ForeignFileError(GroanlabError):
    """An output path holds a file that is not groanlab output; it is kept.

    Its ``parameters`` name ``force``, the overwrite switch of every writing verb (the
    command line's ``--force``), whatever else a verb calls ``force``.
    """


class ParameterError(GroanlabError, ValueError):
    """A model or analysis parameter is unknown or out of its valid range."""


class GroanlabWarning(UserWarning):
    """Base class of groanlab's warnings."""


class RecoveryWarning(GroanlabWarning):
    """Data were damaged; what could be saved was kept and the message says what was lost."""


class DataQualityWarning(GroanlabWarning):
    """Data were read, but something about them is suspicious (gaps, duplicates, clipping)."""


class Terminated(BaseException):
    """The process received SIGTERM: unwinds like Ctrl-C, so temporary files are removed.

    A ``BaseException`` (as ``KeyboardInterrupt``), so that no ``except Exception``
    swallows it.
    """
