"""CURVE key files (the same format gouge-server reads, server/service/curve_keys.h).

    NAME.key         public key, shareable      "public-key = <40 Z85 chars>"
    NAME.key_secret  the pair, mode 0600         "public-key = ...", "secret-key = ..."

A server's key directory holds server.key_secret (and server.key) and one
folder per role — observe/, steer/, admin/ — of client public keys. A client's
key directory holds its own NAME.key_secret and the server's server.key.
"""
from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Tuple, Union

import zmq
import zmq.utils.z85

from gouge.errors import GougeError

ROLES = ("observe", "steer", "admin")
KeySpec = Union[str, os.PathLike, "ClientKeys", Tuple[Union[str, os.PathLike], Union[str, os.PathLike]]]


@dataclass(frozen=True)
class ClientKeys:
    """What a client needs for CURVE: its own pair and the server's public key (Z85)."""

    public: str
    secret: str
    server_public: str


def _fields(path: Path) -> dict:
    out = {}
    try:
        text = path.read_text()
    except OSError as e:
        raise GougeError(f"key file {path}: {e.strerror}") from None
    for line in text.splitlines():
        if line.startswith("#") or "=" not in line:
            continue
        name, _, value = line.partition("=")
        out[name.strip()] = value.strip()
    return out


def _z85(path: Path, value: Optional[str]) -> str:
    if not value or len(value) != 40:
        raise GougeError(f"key file {path}: not a 40-character Z85 CURVE key")
    try:
        zmq.utils.z85.decode(value.encode())
    except (ValueError, KeyError):
        raise GougeError(f"key file {path}: not a 40-character Z85 CURVE key") from None
    return value


def read_public(path: Union[str, os.PathLike]) -> str:
    path = Path(path)
    return _z85(path, _fields(path).get("public-key"))


def read_secret(path: Union[str, os.PathLike]) -> Tuple[str, str]:
    """(public, secret) of NAME.key_secret; refuses a file others can read."""
    path = Path(path)
    try:
        mode = path.stat().st_mode
    except OSError as e:
        raise GougeError(f"secret key {path}: {e.strerror}") from None
    if mode & 0o077:
        raise GougeError(f"secret key {path} can be read by group or others; chmod 600 it")
    fields = _fields(path)
    return _z85(path, fields.get("public-key")), _z85(path, fields.get("secret-key"))


def _write_new(path: Path, text: str, mode: int):
    # O_EXCL: never replace (or write through a symlink to) an existing file.
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, mode)
    except FileExistsError:
        raise GougeError(f"{path} exists; remove the old key first") from None
    with os.fdopen(fd, "w") as f:
        os.fchmod(f.fileno(), mode)  # whatever the umask says
        f.write(text)


def keygen(name: str, out: Union[str, os.PathLike]) -> Tuple[Path, Path]:
    """Writes OUT/NAME.key (0644) and OUT/NAME.key_secret (0600); returns both paths."""
    if not name or "/" in name or name.startswith(".") or name != name.strip():
        raise GougeError(f"key name {name!r}: a plain file name is needed")
    if not zmq.has("curve"):
        raise GougeError("this libzmq was built without CURVE (zmq.has('curve') is False)")
    public, secret = zmq.curve_keypair()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    secret_path, public_path = out / f"{name}.key_secret", out / f"{name}.key"
    _write_new(secret_path, f'# Gouge CURVE key pair "{name}": keep this file secret (mode 0600)\n'
                            f"public-key = {public.decode()}\nsecret-key = {secret.decode()}\n", 0o600)
    _write_new(public_path, f'# Gouge CURVE public key "{name}": shareable\n'
                            f"public-key = {public.decode()}\n", 0o644)
    return public_path, secret_path


def authorize(public_key: Union[str, os.PathLike], server_keys: Union[str, os.PathLike],
              role: str) -> Path:
    """Copies a client's NAME.key into SERVER_KEYS/ROLE/ (the server reads it at
    the next connection); returns the new path."""
    if role not in ROLES:
        raise GougeError(f"role {role!r}: one of {', '.join(ROLES)}")
    source = Path(public_key)
    read_public(source)
    folder = Path(server_keys) / role
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / source.name
    shutil.copyfile(source, target)
    os.chmod(target, 0o644)
    return target


def load_client_keys(keys: KeySpec) -> ClientKeys:
    """keys: ClientKeys; a (secret file, server public file) pair; or a folder
    with server.key and exactly one other NAME.key_secret."""
    if isinstance(keys, ClientKeys):
        return keys
    if isinstance(keys, tuple):
        secret_file, server_file = keys
    else:
        folder = Path(keys)
        if not folder.is_dir():
            raise GougeError(f"client keys {folder}: not a folder (give a folder, or a "
                             "(NAME.key_secret, server.key) pair)")
        secrets = sorted(p for p in folder.glob("*.key_secret") if p.name != "server.key_secret")
        if len(secrets) != 1:
            raise GougeError(f"client keys {folder}: need exactly one NAME.key_secret besides the "
                             f"server's, found {len(secrets)}")
        secret_file, server_file = secrets[0], folder / "server.key"
    public, secret = read_secret(secret_file)
    return ClientKeys(public, secret, read_public(server_file))


def make_curve_client(socket: zmq.Socket, keys: ClientKeys):
    """Sets a socket up as a CURVE client of the server (before connect)."""
    socket.curve_secretkey = keys.secret.encode()
    socket.curve_publickey = keys.public.encode()
    socket.curve_serverkey = keys.server_public.encode()
