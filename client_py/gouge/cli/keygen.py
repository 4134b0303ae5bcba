"""``python -m gouge keygen NAME``: CURVE key pairs for protected servers (docs/deploy.md)."""
from __future__ import annotations

import shutil
from pathlib import Path

from gouge.cli.registry import arg, command


@command("keygen", "write a CURVE key pair OUT/NAME.key and OUT/NAME.key_secret (0600)",
         [arg("name", help="the key's name (a server's own pair is named server)"),
          arg("--out", default=".", help="folder to write the pair into"),
          arg("--server-keys", help="also list the public key in this server key directory "
                                    "(under --role) and copy its server.key next to the pair"),
          arg("--role", choices=["observe", "steer", "admin"], default="observe",
              help="with --server-keys: what the key may do")], server=False)
def cmd_keygen(args):
    from gouge import keys

    public, secret = keys.keygen(args.name, args.out)
    print(f"wrote {public} and {secret} (mode 0600)")
    if args.server_keys:
        listed = keys.authorize(public, args.server_keys, args.role)
        server_public = Path(args.server_keys) / "server.key"
        keys.read_public(server_public)
        shutil.copyfile(server_public, Path(args.out) / "server.key")
        print(f"listed as {args.role} in {listed}; copied {server_public} to {args.out}")
