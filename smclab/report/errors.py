"""The errors of a report request, raised before any notebook runs."""


class ReportError(Exception):
    """A problem with the request (bad name, bad file), found before running."""


class ParameterError(ReportError, ValueError):
    """A parameter is unknown to a notebook or has a value of the wrong type."""
