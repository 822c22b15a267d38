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
