"""`pip install .` into a fresh venv gives a working `import horde` with no
PYTHONPATH. The install reuses the build tree ctest runs in
(HORDE_CMAKE_BUILD_DIR, which setup.py honours), so it only copies the module
that is already built; a user's install configures a fresh build instead.
"""
import os
import pathlib
import subprocess
import sys
import venv

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def build_dir():
    """The CMake build whose python/ folder ctest puts on PYTHONPATH."""
    given = os.environ.get("HORDE_CMAKE_BUILD_DIR")
    if given:
        return pathlib.Path(given)
    for entry in os.environ.get("PYTHONPATH", "").split(os.pathsep):
        p = pathlib.Path(entry)
        if p.name == "python" and (p.parent / "CMakeCache.txt").exists():
            return p.parent
    return None


def test_pip_install_into_a_venv(tmp_path):
    build = build_dir()
    if build is None:
        pytest.skip("no CMake build to reuse (set HORDE_CMAKE_BUILD_DIR)")
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(system_site_packages=True, with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["HORDE_CMAKE_BUILD_DIR"] = str(build)
    env["PIP_NO_INDEX"] = "1"  # offline: numpy and setuptools come from the system
    # Debian's pip runs from the system site-packages the venv sees.
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "--no-build-isolation", "--no-deps", "-q",
         str(REPO)], env=env, capture_output=True, text=True, timeout=300)
    assert install.returncode == 0, install.stdout + install.stderr
    script = ("import horde, pathlib\n"
              "env = horde.make_env('dynamixel', seed=2)\n"
              "obs, _ = env.reset()\n"
              "for _ in range(5): obs, *_ = env.step(0)\n"
              "print(pathlib.Path(horde.__file__).parent.name, len(obs), env.steps)\n")
    run = subprocess.run([str(python), "-c", script], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    where, n_obs, steps = run.stdout.split()
    assert where == "site-packages"  # the venv's copy, not a build folder
    assert int(n_obs) == 10 and int(steps) == 5
