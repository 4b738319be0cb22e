"""`pip install ./client-py` without any registry, into a venv that sees Debian's packages,
as a user installs it; the installed package imports and carries the protocol's messages."""

import subprocess
import sys

from conftest import SOURCE_DIR


def test_pip_installs_the_package_offline(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)],
                   check=True)
    subprocess.run([str(venv / "bin/pip"), "install", "--no-index", "--quiet",
                    str(SOURCE_DIR / "client-py")], check=True, cwd=tmp_path)
    probe = ("import flatland_client as f; "
             "print(f.__version__, f.__file__, f.v1.SensorInfo(depth_scale_m=0.001).ByteSize())")
    done = subprocess.run([str(venv / "bin/python"), "-c", probe], check=True,
                          capture_output=True, text=True, cwd=tmp_path,
                          env={"PATH": str(venv / "bin")})
    version, where, size = done.stdout.split()
    assert version == "0.1.0" and where.startswith(str(venv)) and int(size) == 9
