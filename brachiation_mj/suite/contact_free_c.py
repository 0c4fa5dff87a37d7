"""The batched environment's contact-free bound and its bookkeeping in C (``contact_free.c``).

:class:`~brachiation_mj.suite.vector.BrachiationVectorEnv` decides before each step which
environments cannot come within the touch gap of a bar (``_ContactFreeSteps``), steps those
with MuJoCo's contact and constraint stages off, and checks the bound's assumption after the
step. In numpy that is some forty calls a step, each a few microseconds whatever the batch
size: at B = 256 on 2 threads a tenth of the step. This module does the same in two C loops
over the environments, compiled once into the project's cache (:mod:`brachiation_mj.ccompile`)
and called through ctypes. The numpy path stays the specification and the fallback where no C
compiler is found; both give the same bounds and therefore the same transitions
(tests/test_vector.py).
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from brachiation_mj import ccompile
from brachiation_mj.errors import ParameterError

if TYPE_CHECKING:  # pragma: no cover
    from brachiation_mj.suite.vector import _ContactFreeSteps

#: The C source, beside this module.
SOURCE: Path = Path(__file__).with_name("contact_free.c")
#: Compiler flags: no -ffast-math or contraction, so that the bound is the same IEEE arithmetic
#: as numpy's (NaN states included).
FLAGS: tuple[str, ...] = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")

_P = ctypes.c_void_p
_LIB: ctypes.CDLL | None = None


class _Bound(ctypes.Structure):
    """``bound_t`` of contact_free.c."""

    _fields_ = [("P", ctypes.c_int), ("n_link2", ctypes.c_int), ("ndof", ctypes.c_int),
                ("cx", _P), ("cz", _P), ("ax", _P), ("az", _P), ("dofs", _P),
                ("bx", _P), ("bz", _P), ("half", _P), ("gapc", _P), ("Lh", _P), ("accel", _P),
                ("v0", _P), ("far", ctypes.c_double), ("max_steps", ctypes.c_double),
                ("sxp", ctypes.c_int), ("sxm", ctypes.c_int), ("sqv", ctypes.c_int)]


def library() -> ctypes.CDLL:
    """The compiled kernel (built on first use); ParameterError if it cannot be built."""
    global _LIB
    if _LIB is None:
        lib = ctypes.CDLL(str(ccompile.shared_library(SOURCE, FLAGS, "the contact-free bound")))
        lib.cf_prepare.restype = ctypes.c_int
        lib.cf_prepare.argtypes = [_P, ctypes.c_int, _P, _P, _P, _P, _P, _P, _P, ctypes.c_int, _P,
                                   ctypes.c_int32, _P]
        lib.cf_finish.restype = ctypes.c_int
        lib.cf_finish.argtypes = [_P, ctypes.c_int, _P, _P, ctypes.c_int, ctypes.c_double, _P, _P, _P,
                                  ctypes.c_int32, _P, _P]
        lib.cf_clear_steps.restype = None
        lib.cf_clear_steps.argtypes = [_P, ctypes.c_int, _P, _P, _P, _P, _P, _P]
        _LIB = lib
    return _LIB


def available() -> bool:
    """Whether the kernel can be used here: a C compiler is found and the kernel builds."""
    if not ccompile.compiler_available():
        return False
    try:
        library()
    except (ParameterError, OSError):
        return False
    return True


def _rows(a: np.ndarray, what: str) -> int:
    """The row stride of the 2-d float64 array ``a`` in doubles (its rows may be spaced, as the
    batch's bound fields are; each row's elements must be contiguous)."""
    if a.dtype != np.float64 or a.ndim != 2 or a.strides[1] != 8 or a.strides[0] % 8:
        raise ValueError(f"{what}: rows of contiguous float64 expected, got {a.dtype} {a.strides}")
    return a.strides[0] // 8


class ContactFreeKernel:
    """The C twin of a ``_ContactFreeSteps`` over one environment's fixed batch buffers.

    ``geom_xpos`` (B, ngeom, 3), ``geom_xmat`` (B, ngeom, 9), ``qvel`` and ``saved_qvel``
    (B, nv) are the arrays the env reads (views of the batch's memory, which stays put);
    ``left`` (B,) int64, ``hand_open`` (B,) bool, ``eq_grasp`` (B,) float64 (the grasp
    equality's eq_active) and ``flags`` (B,) int32 (opt.disableflags) are updated in place.
    """

    def __init__(self, bound: _ContactFreeSteps, *, geom_xpos: np.ndarray, geom_xmat: np.ndarray,
                 qvel: np.ndarray, saved_qvel: np.ndarray, left: np.ndarray, hand_open: np.ndarray,
                 eq_grasp: np.ndarray, flags: np.ndarray, base_flags: int, free_flags: int,
                 dqvel_max: float) -> None:
        self._lib = library()
        B = len(left)
        if (left.dtype != np.int64 or hand_open.dtype != np.bool_ or flags.dtype != np.int32
                or not (left.flags.c_contiguous and hand_open.flags.c_contiguous and flags.flags.c_contiguous)):
            raise ValueError("left (int64), hand_open (bool) and flags (int32) must be contiguous")
        P = len(bound._pair_geom)
        rows = bound._pair_rows
        self._keep: list[np.ndarray] = []  # every array whose address the C side holds

        def ptr(a, dtype) -> int:
            a = np.ascontiguousarray(a, dtype=dtype)
            self._keep.append(a)
            return a.ctypes.data

        xz, axis = bound._xz_cols, bound._axis_cols
        self._bound = _Bound(
            P=P, n_link2=bound._n_link2, ndof=len(bound.dofs),
            cx=ptr(xz[rows[:P]], np.int64), cz=ptr(xz[rows[P:]], np.int64),
            ax=ptr(axis[rows[:P]], np.int64), az=ptr(axis[rows[P:]], np.int64),
            dofs=ptr(bound.dofs, np.int64),
            bx=ptr(bound._pair_bar_xz[:P, 0], np.float64), bz=ptr(bound._pair_bar_xz[P:, 0], np.float64),
            half=ptr(bound._pair_half2[:P, 0], np.float64),
            gapc=ptr(bound._pair_gap_clearance[:, 0], np.float64),
            Lh=ptr(bound._pair_L_h, np.float64), accel=ptr(bound._pair_accel[:, 0], np.float64),
            v0=ptr(bound._pair_v0[:, 0], np.float64), far=float(bound._FAR), max_steps=float(bound.MAX_STEPS),
            sxp=_rows(geom_xpos.reshape(B, -1), "geom_xpos"), sxm=_rows(geom_xmat.reshape(B, -1), "geom_xmat"),
            sqv=_rows(qvel, "qvel"))
        if len(bound.dofs) > 8:
            raise ValueError("the kernel bounds at most 8 joints")  # pragma: no cover
        self._b = ctypes.addressof(self._bound)
        self.B = B
        self.free = np.zeros(B, dtype=np.uint8)    # the last step's free envs
        self._redo = np.zeros(B, dtype=np.int64)
        self._n_free = np.zeros(1, dtype=np.int64)
        self._arrays = (geom_xpos, geom_xmat, qvel, saved_qvel, left, hand_open, eq_grasp, flags)
        self._pre = (left.ctypes.data, geom_xpos.ctypes.data, geom_xmat.ctypes.data, qvel.ctypes.data,
                     hand_open.ctypes.data, eq_grasp.ctypes.data, eq_grasp.strides[0] // 8,
                     flags.ctypes.data, int(free_flags), self.free.ctypes.data)
        self._post = (qvel.ctypes.data, saved_qvel.ctypes.data, _rows(saved_qvel, "saved_qvel"),
                      float(dqvel_max), self.free.ctypes.data, left.ctypes.data, flags.ctypes.data,
                      int(base_flags), self._redo.ctypes.data, self._n_free.ctypes.data)
        self._xyz = (geom_xpos.ctypes.data, geom_xmat.ctypes.data, qvel.ctypes.data, hand_open.ctypes.data)

    def prepare(self, stepping: np.ndarray | None) -> int:
        """Bounds for the due envs, the free envs' flags; returns the number of free envs.
        ``stepping``: (B,) bool of the envs this step moves, or None for all."""
        if stepping is None:
            return self._lib.cf_prepare(self._b, self.B, None, *self._pre)
        st = np.ascontiguousarray(stepping, dtype=np.uint8)
        return self._lib.cf_prepare(self._b, self.B, st.ctypes.data, *self._pre)

    def finish(self) -> tuple[np.ndarray, int]:
        """The bound's check after the step: (the envs to step again with contacts, the free
        steps that stand); flags back to base."""
        n = self._lib.cf_finish(self._b, self.B, *self._post)
        return self._redo[:n].copy(), int(self._n_free[0])

    def clear_steps(self, ids: np.ndarray | None = None) -> np.ndarray:
        """``_ContactFreeSteps.clear_steps`` at the buffers' current state, for ``ids`` (default
        all): (n,) int64."""
        ids = np.arange(self.B, dtype=np.int64) if ids is None else np.ascontiguousarray(ids, dtype=np.int64)
        out = np.empty(len(ids), dtype=np.int64)
        self._lib.cf_clear_steps(self._b, len(ids), ids.ctypes.data, *self._xyz, out.ctypes.data)
        return out


__all__ = ["FLAGS", "SOURCE", "ContactFreeKernel", "available", "library"]
