"""Opening and reading an input file, with a failure reported as an InputFileError naming the file (and, for a
byte that is not UTF-8, its line, column and offset)."""

from slamlens.io.errors import InputFileError


class InputText:
    """A text file open for reading (UTF-8): iterate its lines or ``read()`` it; a decoding error becomes an
    InputFileError naming the file, line and byte."""

    def __init__(self, path, handle):
        self.path = path
        self._handle = handle

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._handle.close()
        return False

    def close(self):
        self._handle.close()

    def __iter__(self):
        try:
            yield from self._handle
        except UnicodeDecodeError as exc:
            raise decoding_error(self.path) from exc

    def read(self):
        try:
            return self._handle.read()
        except UnicodeDecodeError as exc:
            raise decoding_error(self.path) from exc


def decoding_error(path):
    """The InputFileError of the first byte of ``path`` that is not UTF-8: its line, column and file offset."""
    offset = 0
    with open(path, "rb") as f:
        for line_no, line in enumerate(f, start=1):
            try:
                line.decode("utf-8")
            except UnicodeDecodeError as exc:
                return InputFileError(path, f"byte 0x{line[exc.start]:02x} at column {exc.start + 1} (file offset "
                                            f"{offset + exc.start}) is not UTF-8 text", line=line_no)  # fmt: skip
            offset += len(line)
    return InputFileError(path, "not UTF-8 text")


def open_input(path, newline=None):
    """``path`` opened for reading UTF-8 text (an InputText); InputFileError (not a bare OSError) if it cannot be
    opened."""
    try:
        return InputText(path, open(path, newline=newline, encoding="utf-8"))
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror}") from exc


def read_input_text(path):
    """The text of ``path``; InputFileError (not a bare OSError) if it cannot be opened or is not UTF-8."""
    with open_input(path) as f:
        return f.read()
