"""The one exception type the project raises for bad parameters and input."""


class VdcError(ValueError):
    """A parameter, setting or input is out of range, non-finite or malformed.

    Subclasses ``ValueError`` so that callers that only know the standard
    library can still catch it.
    """
