"""Typed errors of the runout client: one class per family of the protocol's error codes (PROTOCOL.md 6).

Every error carries the stable ``code`` (a string such as ``"out_of_range"``), the human ``message``, the
``path`` (RFC 6901 JSON pointer into the request, e.g. ``"/config/mu_p"``; ``""`` when the error is not
about a field) and the ``request_id`` of the request it answers. A script catches the family it can act on
(``except runout.NotFoundError``) or the base class ``RunoutError``.

Families rather than one class per code: a caller handles "my request was wrong" the same way whether a
field was missing or out of range, and the code is still on the exception for the rare caller that cares.
"""

__all__ = [
    "RunoutError",
    "InvalidRequestError",
    "LimitExceededError",
    "QuotaExceededError",
    "NotFoundError",
    "ForbiddenError",
    "ConflictError",
    "UnavailableError",
    "VersionMismatchError",
    "ServerError",
    "JobError",
    "ProtocolError",
    "KeyFileError",
    "error_class",
    "from_reply",
]


class RunoutError(Exception):
    """Base of every runout error. ``code``, ``message``, ``path`` and ``request_id`` as the server sent
    them (or as the client made them for an error it found itself)."""

    def __init__(self, code, message, path="", request_id=""):
        self.code = code
        self.message = message
        self.path = path
        self.request_id = request_id
        where = " at %s" % path if path else ""
        super().__init__("%s%s: %s" % (code, where, message))

    #: whether the same request may succeed later (PROTOCOL.md 6, column "retry?")
    retryable = False


class InvalidRequestError(RunoutError):
    """The request itself is wrong: ``parse_error``, ``wrong_type``, ``missing_field``, ``unknown_field``,
    ``out_of_range``, ``invalid_argument``, ``bad_envelope``, ``unknown_request``. ``path`` names the field
    (``/config/mu_p``) and the message the allowed range or values."""


class LimitExceededError(RunoutError):
    """A size limit of the server: message size, nesting, sweep points (``limit_exceeded``)."""


class QuotaExceededError(RunoutError):
    """A per-user quota of the server: queued jobs or core-hours (``quota_exceeded``). The message names
    the count, the limit and the server flag. Retrying succeeds once the user's own jobs have run or been
    cancelled, so it is not marked retryable."""


class NotFoundError(RunoutError):
    """No such job, sweep or file, or one of another user's (``not_found``; the two are not told apart)."""


class ForbiddenError(RunoutError):
    """Not allowed for this user: another user's ``owner``, or ``user`` is not the authenticated one
    (``forbidden``)."""


class ConflictError(RunoutError):
    """Not possible in the job's state (the result of a RUNNING job, cancelling a COMPLETED one), or an
    idempotency key reused with a different request (``conflict``)."""


class UnavailableError(RunoutError):
    """The server cannot take the request now (``unavailable``): it said so, or no reply came after the
    Lazy Pirate retries. Nothing was done; retrying later (with the same idempotency key) is safe."""

    retryable = True


class VersionMismatchError(RunoutError):
    """The server speaks another major protocol version (``version_mismatch``)."""


class ServerError(RunoutError):
    """The server failed: ``internal`` (a bug; report it with the request), ``io`` (it could not read or
    write a file it needed), and any code this client does not know (PROTOCOL.md 2 says to treat those as
    ``internal``; ``code`` keeps the code as sent)."""


class JobError(RunoutError):
    """A job ended without a result: FAILED (``numerical`` or the worker's message) or CANCELLED
    (``cancelled``). Raised by ``Client.wait(..., check=True)``, never by a reply."""


class ProtocolError(RunoutError):
    """A reply this client cannot read (not the signature, not JSON, a fetch chunk of the wrong length).
    ``code`` is ``bad_envelope`` or ``parse_error``, as the CLI reports it."""


class KeyFileError(RunoutError):
    """A CURVE key (client key pair or server public key) that cannot be used: missing, unreadable,
    malformed, or a secret key file that group or others can read. ``path`` is the file."""


_FAMILIES = {
    "parse_error": InvalidRequestError,
    "wrong_type": InvalidRequestError,
    "missing_field": InvalidRequestError,
    "unknown_field": InvalidRequestError,
    "out_of_range": InvalidRequestError,
    "invalid_argument": InvalidRequestError,
    "bad_envelope": InvalidRequestError,
    "unknown_request": InvalidRequestError,
    "limit_exceeded": LimitExceededError,
    "quota_exceeded": QuotaExceededError,
    "not_found": NotFoundError,
    "forbidden": ForbiddenError,
    "conflict": ConflictError,
    "unavailable": UnavailableError,
    "version_mismatch": VersionMismatchError,
    "internal": ServerError,
    "io": ServerError,
    "numerical": JobError,
    "cancelled": JobError,
}

#: every code of PROTOCOL.md 6 but ``ok`` (which is never sent)
PROTOCOL_CODES = tuple(_FAMILIES)


def error_class(code):
    """The exception class for a protocol error code; ``ServerError`` for a code this client does not know."""
    return _FAMILIES.get(code, ServerError)


def from_reply(reply):
    """The exception for an error reply (a decoded JSON body with ``ok`` false)."""
    err = reply.get("error") if isinstance(reply.get("error"), dict) else {}
    code = err.get("code") if isinstance(err.get("code"), str) else "internal"
    return error_class(code)(code, str(err.get("message", "")), str(err.get("path", "") or ""),
                             str(reply.get("request_id", "") or ""))
