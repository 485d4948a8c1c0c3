"""Builds the `selfcharge` extension with the project's CMake (pyproject.toml).

The CMake build directory is $SELFCHARGE_BUILD_DIR if set, else
build/python-ext/ under the source tree; CMAKE_ARGS adds options. Only the
target _selfcharge (and the libraries it links) is built; ccache is used
when installed, as by `make`."""
import os
import pathlib
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

SRC = pathlib.Path(__file__).resolve().parent


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = pathlib.Path(os.environ.get("SELFCHARGE_BUILD_DIR", SRC / "build" / "python-ext")).resolve()
        build.mkdir(parents=True, exist_ok=True)
        env = {**os.environ}
        env.setdefault("CCACHE_BASEDIR", str(SRC))
        gen = ["-G", "Ninja"] if shutil.which("ninja") else []
        subprocess.check_call(
            ["cmake", "-S", str(SRC), "-B", str(build), *gen, "-DCMAKE_BUILD_TYPE=Release",
             "-DSELFCHARGE_PYTHON=ON", "-DSELFCHARGE_BUILD_BENCH=OFF", f"-DPython3_EXECUTABLE={sys.executable}",
             *shlex.split(env.get("CMAKE_ARGS", ""))], env=env)
        jobs = env.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 2)
        subprocess.check_call(["cmake", "--build", str(build), "--target", "_selfcharge", "-j", jobs], env=env)
        pkg = build / "python" / "selfcharge"
        dest = pathlib.Path(self.get_ext_fullpath(ext.name)).parent
        dest.mkdir(parents=True, exist_ok=True)
        for f in pkg.iterdir():
            if f.suffix in (".py", ".so"):
                shutil.copy2(f, dest / f.name)


setup(
    packages=["selfcharge"],
    package_dir={"": "python"},
    ext_modules=[CMakeExtension("selfcharge._selfcharge")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
