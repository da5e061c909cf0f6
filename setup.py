"""The native part of `pip install .` (pyproject.toml holds the metadata).

build_ext configures and builds the CMake target aos_python (the module aos._core) for the
interpreter that runs the build, then puts the module and the shipped models
(models/ -> aos/models/, found by aos.model_path) into the package. AOS_BUILD_DIR reuses a
configured build tree whose Python3_EXECUTABLE is ABI-compatible (the tests do); the
default is build/pip-<python tag>. CMAKE_BUILD_PARALLEL_LEVEL sets the jobs (default:
the CPU count).
"""
import glob
import os
import shutil
import subprocess
import sys
import sysconfig

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

SOURCE = os.path.dirname(os.path.abspath(__file__))


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        tag = sysconfig.get_config_var("SOABI") or f"py{sys.version_info.major}{sys.version_info.minor}"
        build_dir = os.environ.get("AOS_BUILD_DIR") or os.path.join(SOURCE, "build", f"pip-{tag}")
        if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
            subprocess.run(["cmake", "-S", SOURCE, "-B", build_dir, "-DCMAKE_BUILD_TYPE=Release",
                            f"-DPython3_EXECUTABLE={sys.executable}", "-DAOS_BUILD_PYTHON=ON"], check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 1)
        subprocess.run(["cmake", "--build", build_dir, "--target", "aos_python", "-j", jobs], check=True)
        built = glob.glob(os.path.join(build_dir, "python", "aos", "_core*.so"))
        if len(built) != 1:
            raise RuntimeError(f"{build_dir}/python/aos: expected one _core*.so, found {built}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built[0], target)
        # The shipped models, so that the defaults work from any folder.
        models = os.path.join(os.path.dirname(target), "models")
        shutil.rmtree(models, ignore_errors=True)
        shutil.copytree(os.path.join(SOURCE, "models"), models,
                        ignore=shutil.ignore_patterns("*.ckpt", "*_curves.*"))


setup(ext_modules=[Extension("aos._core", sources=[])], cmdclass={"build_ext": CMakeBuild})
