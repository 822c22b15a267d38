"""Errors a user can act on.

Every problem with the input is a :class:`SceneError` that names the file,
the table and the key, and says what was expected. The CLI prints
``str(error)`` as one line and exits with status 2.
"""

from __future__ import annotations


class ScanshadeError(Exception):
    """Base class of the errors scanshade reports to its users."""


class SceneError(ScanshadeError):
    """Bad input: one line naming the file, the table and the key.

    ``table`` is a dotted path such as ``"object.0.material"`` (arrays of
    tables are indexed from 0, as in a sweep's key paths); ``key`` is the
    key inside it, or ``""`` when the whole table or file is at fault.
    """

    def __init__(self, file: str, table: str, key: str, message: str):
        self.file = str(file)
        self.table = table
        self.key = key
        self.message = message
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = f"[{self.table}]" if self.table else "(top level)"
        if self.key:
            where += f" {self.key}"
        return f"{self.file}: {where}: {self.message}"


class MeshFileError(SceneError):
    """A mesh file drawn on its own (`scanshade render MODEL`) that cannot be drawn: one line that
    names the file as it was given, with no scene table to name."""

    def __init__(self, file: str, message: str):
        super().__init__(file, "", "mesh", message)

    def __str__(self) -> str:
        return f"{self.file}: {self.message}"


class ScanshadeWarning(UserWarning):
    """Input drawn otherwise than it asks (a mesh file's texture that cannot be read, say): one line
    naming the file; the CLI prints it as ``scanshade: warning: ...``."""


def warnings_as_lines() -> None:
    """Show every ScanshadeWarning, each time it is given, as one line ``scanshade: warning: ...`` on
    stderr (the command's way; the Python API leaves warnings to the caller's settings)."""
    import sys
    import warnings

    shown = warnings.showwarning
    if getattr(shown, "one_line", False):
        return

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ScanshadeWarning):
            print(f"scanshade: warning: {message}", file=sys.stderr)
        else:
            shown(message, category, filename, lineno, file, line)

    show.one_line = True
    warnings.showwarning = show
    warnings.simplefilter("always", ScanshadeWarning)
