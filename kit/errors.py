"""The one exception users can cause.

Anything a user can get wrong (a bad scenario, a bad serial line, a missing
port, an unwritable folder) raises :class:`KitError` with one message that names
the file, field or port.  ``kit`` prints it and exits with status 2, never with a
traceback.
"""


class KitError(Exception):
    """An error the user can fix; its message says what and where."""
