"""Opening and reading an input file, with a failure reported as an InputFileError naming the file."""

from slamlens.io.errors import InputFileError


def open_input(path, newline=None):
    """``open(path)`` for reading text; InputFileError (not a bare OSError) if it cannot be opened."""
    try:
        return open(path, newline=newline)
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from exc


def read_input_text(path):
    """The text of ``path``; InputFileError (not a bare OSError) if it cannot be opened."""
    with open_input(path) as f:
        return f.read()
