"""User-facing errors: anything the CLI should report as one line, without a traceback."""


class InputError(ValueError):
    """Bad input from the user: a file, a parameter, a configuration.

    The CLI prints ``qubo-bench: error: <message>`` and exits with status 2. Being a
    ``ValueError``, it is also what library callers expect from bad arguments.
    """
