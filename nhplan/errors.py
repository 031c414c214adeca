"""The project's error types.

Every problem with user input becomes an :class:`NhplanError` whose message is one
line naming the file, the entry and the problem, e.g.::

    maps/lot.yaml: obstacles[3].polygon: needs at least 3 vertices, got 2

The CLI prints that line and exits with status 2. "No path found" is not an
error: it is a status of the planning result.
"""

from __future__ import annotations


class NhplanError(Exception):
    """Bad input, reported as ``file: entry: problem``.

    Parameters
    ----------
    message : str
        What is wrong, in words a user can act on.
    file : str, optional
        The file the input came from.
    entry : str, optional
        Where in the file, e.g. ``obstacles[3].radius`` or ``queries[park].start``.
    """

    def __init__(self, message: str, file: str | None = None, entry: str | None = None):
        self.message = message
        self.file = file
        self.entry = entry
        super().__init__(self.line())

    def line(self) -> str:
        parts = [p for p in (self.file, self.entry) if p]
        return ": ".join(parts + [self.message])

    def __str__(self) -> str:  # pragma: no cover - trivial
        return self.line()

    def within(self, file: str | None = None, entry: str | None = None) -> "NhplanError":
        """Return the same error with its file and (prefixed) entry filled in."""
        if file and not self.file:
            self.file = file
        if entry:
            self.entry = f"{entry}.{self.entry}" if self.entry else entry
        self.args = (self.line(),)
        return self


class MapError(NhplanError):
    """A map file that cannot be read or is not valid."""


class VehicleError(NhplanError):
    """A vehicle spec or preset that is not valid."""


class QueryError(NhplanError):
    """A start or goal that is malformed, outside the bounds or in collision."""
