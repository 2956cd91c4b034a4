"""The one error type for bad input files: it names the file, the line (when known) and the problem."""


class InputFileError(ValueError):
    """Raised for malformed input; message is ``path:line: problem`` (line omitted when not applicable)."""

    def __init__(self, path, problem, line=None):
        self.path = str(path)
        self.line = line
        self.problem = problem
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {problem}")
