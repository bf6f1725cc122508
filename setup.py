"""Builds the `horde` extension module with the project's CMake.

pyproject.toml holds the package's description; this file only teaches
setuptools' build_ext to run CMake for the target horde_python and copy the
module it builds. By default each install configures a fresh Release build
under setuptools' folder build-pip/. HORDE_CMAKE_BUILD_DIR=DIR takes the
module already built in the CMake build directory DIR as it is (it is built
there first only when it is missing), so a tree that is built installs in
seconds; bring DIR up to date first if the sources changed.
`pip install -e .` puts the module in the repository's root (ignored by git);
after changing the C++ code, run it again to rebuild and copy the module.
HORDE_CMAKE_ARGS adds arguments to the configure step, HORDE_BUILD_JOBS sets
the parallel jobs (default: the CPUs).
"""
import os
import pathlib
import shlex
import shutil
import subprocess
import sys
import sysconfig

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent


class CMakeExtension(Extension):
    """An extension that CMake builds: no sources for setuptools to compile."""

    def __init__(self, name, target):
        super().__init__(name, sources=[])
        self.target = target


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        given = os.environ.get("HORDE_CMAKE_BUILD_DIR")
        build_dir = pathlib.Path(given).resolve() if given else pathlib.Path(
            self.build_temp).resolve() / "cmake"
        # The module for this interpreter (horde.cpython-311-x86_64-linux-gnu.so).
        built = build_dir / "python" / ("horde" + sysconfig.get_config_var("EXT_SUFFIX"))
        if given and built.exists():
            self.announce(f"using the module built in {build_dir}", level=2)
            self.install_module(built, ext)
            return
        if not (build_dir / "CMakeCache.txt").exists():
            configure = ["cmake", "-S", str(ROOT), "-B", str(build_dir),
                         "-DCMAKE_BUILD_TYPE=Release", "-DHORDE_BUILD_PYTHON=ON",
                         f"-DPython_EXECUTABLE={sys.executable}",
                         f"-DPYTHON_EXECUTABLE={sys.executable}"]
            if shutil.which("ninja"):
                configure += ["-G", "Ninja"]
            configure += shlex.split(os.environ.get("HORDE_CMAKE_ARGS", ""))
            self.announce(" ".join(configure), level=2)
            subprocess.run(configure, check=True)
        jobs = os.environ.get("HORDE_BUILD_JOBS", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "--build", str(build_dir), "--target", ext.target,
                        "--parallel", jobs], check=True)
        if not built.exists():
            sys.exit(f"setup.py: the build in {build_dir} made no {built.name}")
        self.install_module(built, ext)

    def install_module(self, built, ext):
        out = pathlib.Path(self.get_ext_fullpath(ext.name))
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, out)


# One extension module and no Python packages: the repository's folders
# (src/, tests/, ...) are not for setuptools to discover.
# setuptools' own build folders go under build-pip/ (ignored, like every
# build*/ folder), not into build/, the default CMake build.
(ROOT / "build-pip").mkdir(exist_ok=True)
setup(ext_modules=[CMakeExtension("horde", target="horde_python")],
      cmdclass={"build_ext": CMakeBuild}, packages=[], py_modules=[],
      options={"build": {"build_base": str(ROOT / "build-pip")},
               "egg_info": {"egg_base": str(ROOT / "build-pip")}})
