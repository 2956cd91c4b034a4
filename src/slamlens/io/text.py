"""Reading an input file's text, with a read failure reported as an InputFileError naming the file."""

from pathlib import Path

from slamlens.io.errors import InputFileError


def read_input_text(path):
    """The text of ``path``; InputFileError (not a bare OSError) if it cannot be read."""
    try:
        return Path(path).read_text()
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from exc
