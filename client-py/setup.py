# Flatland's Python client. `pip install ./client-py` builds it from this checkout with the
# system's setuptools and protoc (no registry): the protocol's messages are generated from
# ../proto at build time.
import pathlib
import shutil
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py

PROTO_DIR = pathlib.Path(__file__).resolve().parent.parent / "proto" / "flatland" / "v1"


class BuildWithProtocol(build_py):
    def run(self):
        super().run()
        protoc = shutil.which("protoc")
        if not protoc:
            sys.exit("flatland_client: protoc not found (Debian: apt install protobuf-compiler)")
        if not (PROTO_DIR / "flatland.proto").exists():
            sys.exit(f"flatland_client: no {PROTO_DIR / 'flatland.proto'}: build from a checkout")
        out = pathlib.Path(self.build_lib) / "flatland_client" / "_proto"
        out.mkdir(parents=True, exist_ok=True)
        (out / "__init__.py").write_text('"""Generated from proto/flatland/v1."""\n')
        subprocess.run([protoc, f"-I{PROTO_DIR}", f"--python_out={out}", "flatland.proto"],
                       check=True)


setup(
    name="flatland_client",
    version="0.1.0",
    description="Python client of the Flatland terrain mapping and teleoperation server",
    packages=["flatland_client"],
    python_requires=">=3.9",
    install_requires=["websockets>=10", "protobuf>=3.20"],
    cmdclass={"build_py": BuildWithProtocol},
)
