"""Build of brachiation_mj: the pure-Python package, its MJCF assets and one C extension.

setuptools is the build backend because the package compiles one C file at install: the
batched environment's kernel (brachiation_mj/suite/batched/kernel.c), an ``Extension`` built
by the standard ``build_ext`` with the compiler Python was built with, so that nothing is
compiled at run time. The extension is a plain C library (an empty ``PyInit_kernel_c``) that
brachiation_mj.suite.batched.kernel loads with ctypes. The metadata and the console script are
in pyproject.toml's [project] table; this file says what goes into the wheel:

* the package ``brachiation_mj`` (every subpackage), its ``py.typed`` marker (PEP 561: the
  package's annotations are its type information) and the extension;
* the shipped branches of the paper's robot's swing problems
  (``brachiation_mj/planning/collocation/branches/*.npz``, written by scripts/ship_branches.py);
* the source tree's ``assets/`` as ``brachiation_mj/assets`` (brachiation_mj.mjcf.loader finds
  it inside the installed package, else, in a source checkout or an editable install, beside
  the package).

The sdist's extra files (tests, scripts, Makefile, docs/background/paper.md) are listed in MANIFEST.in.
"""

import hashlib
import sys
from pathlib import Path

from setuptools import Extension, find_packages, setup
from setuptools.command.build_ext import build_ext

# No -ffast-math and no contraction into fused multiply-adds: the kernel must do numpy's IEEE
# arithmetic (its contact-free bound, observations and rewards are compared bit for bit).
UNIX_FLAGS = ["-O2", "-ffp-contract=off"]
MSVC_FLAGS = ["/O2", "/fp:precise"]


class BuildKernel(build_ext):
    """build_ext with the kernel's floating-point flags for the compiler in use, and the
    SHA-256 of its source compiled in (the loader refuses a library built from another
    kernel.c: an editable install whose C changed since)."""

    def build_extensions(self):
        flags = MSVC_FLAGS if self.compiler.compiler_type == "msvc" else UNIX_FLAGS
        for ext in self.extensions:
            ext.extra_compile_args = [*ext.extra_compile_args, *flags]
            digest = hashlib.sha256(Path(ext.sources[0]).read_bytes()).hexdigest()
            ext.define_macros = [*ext.define_macros, ("KERNEL_SOURCE_SHA256", f'"{digest}"')]
        super().build_extensions()


setup(
    packages=[*find_packages(include=["brachiation_mj", "brachiation_mj.*"]), "brachiation_mj.assets"],
    package_dir={"brachiation_mj.assets": "assets"},
    package_data={
        "brachiation_mj": ["py.typed"],
        "brachiation_mj.assets": ["*.xml"],
        "brachiation_mj.planning.collocation": ["branches/*.npz"],
    },
    ext_modules=[
        Extension(
            "brachiation_mj.suite.batched.kernel_c",
            sources=["brachiation_mj/suite/batched/kernel.c"],
            libraries=[] if sys.platform == "win32" else ["m"],
        )
    ],
    cmdclass={"build_ext": BuildKernel},
)
