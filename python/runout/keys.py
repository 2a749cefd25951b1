"""CURVE keys for a client of a secured runoutd (PROTOCOL.md 4), in the formats the server and the CLI use.

- The client's key pair: a JSON file ``{"schema": "runout.key/1", "public_key": "<Z85>", "secret_key":
  "<Z85>"}`` (40-character Z85 strings, 32-byte keys). Found, in order, from the ``key=`` argument, the
  environment variable ``RUNOUT_KEY``, or ``$XDG_CONFIG_HOME/runout/key.json`` (else
  ``~/.config/runout/key.json``). A key file that group or others may read is refused: its secret key is the
  user's identity on the server.
- The server's public key: ``server_key=`` as a file (the same JSON with only ``public_key``, or one Z85
  line) or as a Z85 string, else ``RUNOUT_SERVER_KEY`` (a file or a string), else
  ``$XDG_CONFIG_HOME/runout/server.pub`` (else ``~/.config/runout/server.pub``).

CURVE is used when a server key is found; then the client key pair must be found too. Without a server key
the client connects in plain mode, which is runoutd's loopback default.
"""

import json
import os
import stat

from .errors import KeyFileError

__all__ = ["KeyPair", "load_keypair", "load_server_key", "resolve_curve", "config_dir"]

SCHEMA = "runout.key/1"
_Z85_CHARS = set("0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#")


class KeyPair:
    """A client's CURVE key pair, both halves as 40-character Z85 strings."""

    def __init__(self, public_key, secret_key):
        self.public_key = public_key
        self.secret_key = secret_key

    def __repr__(self):  # never print the secret
        return "KeyPair(public_key=%r)" % self.public_key


def config_dir(env=None):
    """``$XDG_CONFIG_HOME/runout`` when XDG_CONFIG_HOME is set and absolute, else ``~/.config/runout``."""
    env = os.environ if env is None else env
    xdg = env.get("XDG_CONFIG_HOME", "")
    base = xdg if xdg and os.path.isabs(xdg) else os.path.join(os.path.expanduser("~"), ".config")
    return os.path.join(base, "runout")


def _check_z85(value, what, path):
    if not isinstance(value, str) or len(value) != 40 or not set(value) <= _Z85_CHARS:
        raise KeyFileError("invalid_argument", "%s must be a 40-character Z85 string" % what, path)
    return value


def _read_json_key(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise KeyFileError("io", "cannot read key file: %s" % e.strerror, path) from None
    stripped = text.strip()
    if not stripped.startswith("{"):
        return None, stripped
    try:
        doc = json.loads(stripped)
    except ValueError as e:
        raise KeyFileError("invalid_argument", "key file is not JSON: %s" % e, path) from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise KeyFileError("invalid_argument", 'key file needs "schema": "%s"' % SCHEMA, path)
    return doc, None


def load_keypair(path):
    """The client key pair in the JSON file ``path``. Raises KeyFileError when the file is missing,
    malformed, or readable by group or others (mode must be 0600 or stricter)."""
    try:
        st = os.stat(path)
    except OSError as e:
        raise KeyFileError("io", "cannot read key file: %s" % e.strerror, path) from None
    if st.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeyFileError("forbidden", "key file is accessible by group or others (mode %03o); "
                           "run chmod 600 on it" % stat.S_IMODE(st.st_mode), path)
    doc, _ = _read_json_key(path)
    if doc is None:
        raise KeyFileError("invalid_argument", "a client key file is JSON with public_key and secret_key", path)
    return KeyPair(_check_z85(doc.get("public_key"), "public_key", path),
                   _check_z85(doc.get("secret_key"), "secret_key", path))


def load_server_key(value):
    """The server's public key (Z85) from ``value``: a path to a key file (JSON with ``public_key``, or one
    Z85 line) or a Z85 string itself."""
    if isinstance(value, bytes):
        value = value.decode("ascii", "replace")
    if os.path.exists(value):
        doc, line = _read_json_key(value)
        if doc is not None:
            return _check_z85(doc.get("public_key"), "public_key", value)
        return _check_z85(line, "server public key", value)
    if len(value) == 40 and set(value) <= _Z85_CHARS:
        return value
    raise KeyFileError("invalid_argument", "server key is neither a key file nor a 40-character Z85 string",
                       value if os.sep in value else "")


def resolve_curve(key=None, server_key=None, env=None):
    """``(KeyPair, server public key)`` to connect with CURVE, or ``None`` for plain mode.

    ``key``: a KeyPair or a key file path; ``server_key``: a path or a Z85 string. Either may be None to
    look in the environment and the config folder (module doc). ``server_key=False`` forces plain mode."""
    env = os.environ if env is None else env
    if server_key is False:
        return None
    if server_key is None:
        server_key = env.get("RUNOUT_SERVER_KEY") or None
    if server_key is None:
        default = os.path.join(config_dir(env), "server.pub")
        if os.path.exists(default):
            server_key = default
    if server_key is None:
        if key is not None:
            raise KeyFileError("invalid_argument", "a client key was given but no server key (server_key=, "
                               "RUNOUT_SERVER_KEY or %s)" % os.path.join(config_dir(env), "server.pub"))
        return None
    server_public = load_server_key(server_key)
    if isinstance(key, KeyPair):
        pair = key
    else:
        path = key or env.get("RUNOUT_KEY") or os.path.join(config_dir(env), "key.json")
        pair = load_keypair(path)
    return pair, server_public
