"""Keys of stored results by content: a result is reused only for the same input bytes.

A stored result (a batch's per-recording result, a campaign's run) is valid for the
exact bytes it was computed from, the settings it was computed with and the groanlab
that computed it; never for a path alone, whose file may have been replaced since.
:class:`ResumeKey` holds the three parts and one digest of them; :func:`resume_key`
makes it for a file.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import asdict, dataclass

#: Bytes read at a time when hashing a file.
CHUNK_BYTES = 1 << 20


def file_sha256(path: str | os.PathLike) -> str:
    """The sha256 (hex) of the bytes of the file ``path``, read in 1 MiB chunks.

    Raises
    ------
    OSError
        The file cannot be read.
    """
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(CHUNK_BYTES):
            digest.update(chunk)
    return digest.hexdigest()


@dataclass(frozen=True)
class ResumeKey:
    """What a stored result was computed from.

    Attributes
    ----------
    content_sha256 : str
        sha256 of the input file's bytes (hex).
    settings : str
        Fingerprint of everything else that changes the result (e.g. a spec's).
    version : str
        groanlab's version.
    """

    content_sha256: str
    settings: str
    version: str

    @property
    def digest(self) -> str:
        """One sha256 (hex) of the three parts: equal digests, equal inputs."""
        text = "\0".join((self.content_sha256, self.settings, self.version))
        return hashlib.sha256(text.encode()).hexdigest()

    def to_dict(self) -> dict[str, str]:
        return {**asdict(self), "digest": self.digest}


def resume_key(path: str | os.PathLike, settings: str, version: str) -> ResumeKey | None:
    """The :class:`ResumeKey` of the file ``path``, or ``None`` if it cannot be read."""
    try:
        return ResumeKey(file_sha256(path), settings, version)
    except OSError:
        return None


def matches(stored: dict, key: ResumeKey | None) -> bool:
    """Whether a stored result (its ``"resume_key"`` entry) was computed from ``key``."""
    entry = stored.get("resume_key") if isinstance(stored, dict) else None
    return key is not None and isinstance(entry, dict) and entry.get("digest") == key.digest
