"""Builds the protocol bindings with the package, so that an installed copy of
client_py is complete without the C++ build.

``gouge/_proto/gouge_pb2.py`` is generated from ``proto/gouge.proto`` (a
copy of the repository's ``proto/gouge.proto``, kept identical by a test) with
protoc: $PROTOC, else ``protoc`` on PATH (Debian: protobuf-compiler), else
grpcio-tools' bundled compiler if installed. Metadata is in pyproject.toml,
but for the client's dependencies, which are here (``dependencies``).
"""
import importlib.metadata
import os
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
PROTO = HERE / "proto" / "gouge.proto"


def _protoc_command():
    explicit = os.environ.get("PROTOC") or shutil.which("protoc")
    if explicit:
        return [explicit]
    try:
        import grpc_tools.protoc  # noqa: F401
    except ImportError:
        sys.exit("gouge: protoc not found, needed to build the protocol bindings: install "
                 "protobuf-compiler (Debian/Ubuntu), protobuf (Homebrew) or grpcio-tools (pip), "
                 "or set PROTOC to its path")
    return [sys.executable, "-m", "grpc_tools.protoc"]


def generate_bindings(target: Path):
    target.mkdir(parents=True, exist_ok=True)
    subprocess.run(_protoc_command() + [f"-I{PROTO.parent}", f"--python_out={target}", str(PROTO)],
                   check=True)
    (target / "__init__.py").write_text('"""Generated from proto/gouge.proto at build time."""\n')


class BuildPyWithBindings(build_py):
    """build_py, then protoc into the built package (into the source tree for
    an editable install, which imports from there)."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            generate_bindings(HERE / "gouge" / "_proto")
        else:
            generate_bindings(Path(self.build_lib) / "gouge" / "_proto")


def h5py_requirement() -> str:
    """The distribution that provides the h5py module here. Debian's
    python3-h5py registers as "h5py._debian_h5py_serial" (or _mpi), so a pip
    that asks for "h5py" without an index would find none and refuse: a
    client installed over Debian's packages names the distribution that is
    there (docs/install.md)."""
    try:
        importlib.metadata.distribution("h5py")
        return "h5py"
    except importlib.metadata.PackageNotFoundError:
        pass
    for dist in importlib.metadata.distributions():
        name = dist.metadata["Name"] or ""
        if name.lower().startswith("h5py.") and "h5py" in (dist.read_text("top_level.txt") or "h5py").split():
            return name
    return "h5py"


setup(cmdclass={"build_py": BuildPyWithBindings},
      install_requires=["pyzmq", "protobuf", "numpy", h5py_requirement(), "tqdm"])
