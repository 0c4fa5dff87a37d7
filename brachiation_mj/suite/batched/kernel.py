"""The batched environment's per-step bookkeeping in C (``kernel.c``), built with the package.

Each step, :class:`~brachiation_mj.suite.batched.env.BrachiationVectorEnv` checks and clips the
actions, saves the state, decides which environments cannot come within the touch gap of a
bar (:class:`~.contact_bound.ContactFreeSteps`) and steps those with MuJoCo's contact and
constraint stages off, checks the bound's assumption after the step, looks for divergence,
contacts, the release and the time limit, and counts the episode's steps. In numpy that is some
sixty calls a step, each a few microseconds whatever the batch size: at B = 256 on 2 threads a
fifth of the step. ``kernel.c`` does it in a few C loops over the environments. It is compiled
when the package is built (setup.py: the extension module :data:`EXTENSION`, a plain C library
with an empty ``PyInit``), found with :func:`importlib.util.find_spec` and called through
ctypes; nothing is compiled at run time. The contact lists, the touches, the reward's distance
and ``exp`` stay in numpy (their float64 values are the task's). The numpy path stays the
specification, and runs where the extension is not built (a source checkout without a build):
:func:`available` and the env's ``backend`` say which runs; both give the same transitions
(tests/suite/batched/test_env.py).

It is over 500 lines because it is one concept, the binding of ``kernel.c``: its C structs
mirrored field by field, its functions' signatures, and the calls that fill the structs from
the env's :class:`~.buffers.BatchBuffers` each step; apart, a struct and the code that fills
it would have to change together across modules.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
from pathlib import Path

import numpy as np

from brachiation_mj.suite.batched.buffers import BatchBuffers, BatchLayout
from brachiation_mj.suite.batched.contact_bound import ContactFreeSteps
from brachiation_mj.suite.batched.grasp import GRASPED_CODE, RUNNING_CODE, TIME_LIMIT_CODE
from brachiation_mj.suite.batched.hand_velocity import HandVelocity

#: The extension module setup.py builds from kernel.c (loaded with ctypes, not imported).
EXTENSION = "brachiation_mj.suite.batched.kernel_c"
#: The C source, beside this module (installed with it).
SOURCE: Path = Path(__file__).with_name("kernel.c")

_P = ctypes.c_void_p
_LIB: ctypes.CDLL | None = None
_MISSING: str | None = None  # why the library could not be loaded, once tried

_I, _I8, _I32, _I64, _D = ctypes.c_int, ctypes.c_int8, ctypes.c_int32, ctypes.c_int64, ctypes.c_double
#: kernel.c's functions (besides ``vk_source_sha256``, read first): the return type and the
#: argument types of each, in its C signature's order.
_SIGNATURES: dict[str, tuple[type | None, list[type]]] = {
    "cf_clear_steps": (None, [_P, _I, _P, _P, _P, _P, _P, _P]),
    "vk_actions": (_I, [_I, _P, _P, _P, _I, _P]),
    "vk_prepare": (_I, [_P, _I, _P, _P, _P, _I, _P, _I, _I, _P, _I, _P, _P, _P, _P, _P, _P, _I, _P, _I32, _P]),
    "vk_detect": (_I, [_I, _P, _P]),
    "vk_post": (_I, [_P, _I, _P, _P, _P, _I, _D, _P, _P, _P, _I32, _P, _P, _P, _P, _I, _P]),
    "vk_end": (None, [_I, _P, _P, _I8, _I8, _P, _D, _P, _P, _P]),
    "vk_sincos": (None, [_I64, _P, _P, _P]),
    "vk_observe": (None, [_I, _P]),
    "vk_reward_arg": (None, [_I, _P, _P, _I8, _D, _D, _P]),
}


class _Bound(ctypes.Structure):
    """``bound_t`` of kernel.c."""

    _fields_ = [
        ("P", ctypes.c_int),
        ("n_link2", ctypes.c_int),
        ("ndof", ctypes.c_int),
        ("cx", _P),
        ("cz", _P),
        ("ax", _P),
        ("az", _P),
        ("dofs", _P),
        ("bx", _P),
        ("bz", _P),
        ("half", _P),
        ("gapc", _P),
        ("Lh", _P),
        ("accel", _P),
        ("v0", _P),
        ("far", ctypes.c_double),
        ("max_steps", ctypes.c_double),
        ("sxp", ctypes.c_int),
        ("sxm", ctypes.c_int),
        ("sqv", ctypes.c_int),
    ]


class _Detect(ctypes.Structure):
    """``detect_t`` of kernel.c."""

    _fields_ = [
        ("status", _P),
        ("running", ctypes.c_int8),
        ("warn", _P),
        ("s_warn", ctypes.c_int),
        ("e_warn", ctypes.c_int),
        ("saved_warn", _P),
        ("n_warn", ctypes.c_int),
        ("ncon", _P),
        ("released", _P),
        ("hx", _P),
        ("hz", _P),
        ("s_h", ctypes.c_int),
        ("rx", _P),
        ("rz", _P),
        ("s_r", ctypes.c_int),
        ("release_m", ctypes.c_double),
        ("t", _P),
        ("s_t", ctypes.c_int),
        ("late_s", ctypes.c_double),
        ("diverged", _P),
        ("n_div", _P),
        ("touching", _P),
        ("n_touch", _P),
        ("release", _P),
        ("n_rel", _P),
        ("ambiguous", _P),
        ("n_amb", _P),
        ("released_w", _P),
        ("release_time", _P),
        ("hand_open", _P),
        ("left", _P),
        ("contype", _P),
        ("conaffinity", _P),
        ("s_geom", ctypes.c_int),
        ("n_link2", ctypes.c_int),
        ("link2", _P),
        ("closed_contype", _P),
        ("closed_conaffinity", _P),
    ]


class _Observe(ctypes.Structure):
    """``observe_t`` of kernel.c."""

    _fields_ = [
        ("state", _P),
        ("n_state", ctypes.c_int),
        ("cols", _P),
        ("tx", _P),
        ("tz", _P),
        ("s_t", ctypes.c_int),
        ("hx", _P),
        ("hz", _P),
        ("s_h", ctypes.c_int),
        ("vx", _P),
        ("vz", _P),
        ("s_v", ctypes.c_int),
        ("time_limit", ctypes.c_double),
        ("obs64", _P),
        ("obs32", _P),
        ("computed", ctypes.c_int),
        ("cdof", _P),
        ("s_cdof", ctypes.c_int),
        ("n_chain", ctypes.c_int),
        ("chain", _P),
        ("qvel_col", ctypes.c_int),
        ("sx", _P),
        ("cx", _P),
        ("s_c", ctypes.c_int),
    ]


def library() -> ctypes.CDLL:
    """The kernel library built with the package (:data:`EXTENSION`), loaded once a process;
    OSError naming what is missing where it is not built (see :func:`available`)."""
    global _LIB, _MISSING
    if _LIB is None:
        if _MISSING is not None:
            raise OSError(_MISSING)
        try:
            spec = importlib.util.find_spec(EXTENSION)
        except ImportError:  # pragma: no cover - the package itself is not importable
            spec = None
        if spec is None or not spec.origin:
            _MISSING = (
                f"the batched environment's C kernel {EXTENSION} is not built (a source "
                "checkout without a build: pip install -e . builds it)"
            )
            raise OSError(_MISSING)
        try:
            lib = ctypes.CDLL(spec.origin)
        except OSError as exc:
            _MISSING = f"the batched environment's C kernel {spec.origin} does not load: {exc}"
            raise OSError(_MISSING) from exc
        lib.vk_source_sha256.restype = ctypes.c_char_p
        lib.vk_source_sha256.argtypes = []
        built = lib.vk_source_sha256().decode()
        if SOURCE.is_file() and built != hashlib.sha256(SOURCE.read_bytes()).hexdigest():
            _MISSING = (
                f"the batched environment's C kernel {spec.origin} was built from another "
                f"{SOURCE.name} (an editable install older than its source: pip install -e . again)"
            )
            raise OSError(_MISSING)
        for name, (restype, argtypes) in _SIGNATURES.items():
            function = getattr(lib, name)
            function.restype = restype
            function.argtypes = argtypes
        _LIB = lib
    return _LIB


def _address(a: np.ndarray | None) -> int | None:
    """The address of a contiguous array's data, or None (C's NULL)."""
    return None if a is None else a.ctypes.data


_TRIG_SAME: bool | None = None


def trig_matches_numpy() -> bool:
    """Whether the C library's sin and cos give numpy's float64 values bit for bit, on 400,000
    angles (uniform in [-8, 8] rad, the joint angles' range and beyond, and near multiples of
    pi/4); only then does the kernel compute the observations (:meth:`VectorKernel.observe`),
    which must equal the task's. Checked once a process."""
    global _TRIG_SAME
    if _TRIG_SAME is None:
        rng = np.random.default_rng(0)
        x = np.concatenate(
            [
                rng.uniform(-8.0, 8.0, 300_000),
                np.repeat(np.arange(-40, 41) * np.pi / 4, 1235)[:100_000] + rng.normal(0.0, 1e-6, 100_000),
            ]
        )
        s, c = np.empty_like(x), np.empty_like(x)
        library().vk_sincos(x.size, x.ctypes.data, s.ctypes.data, c.ctypes.data)
        _TRIG_SAME = bool(np.array_equal(s, np.sin(x)) and np.array_equal(c, np.cos(x)))
    return _TRIG_SAME


def available() -> bool:
    """Whether the kernel built with the package is here and loads (else the env steps in numpy)."""
    try:
        library()
    except OSError:
        return False
    return True


def unavailable_reason() -> str | None:
    """Why :func:`available` is False (the extension is not built, or does not load), else None."""
    return None if available() else _MISSING


def _rows(a: np.ndarray, what: str, dtype=np.float64) -> int:
    """The row stride of the 2-d array ``a`` in elements (its rows may be spaced, as the batch's
    bound fields are; each row's elements must be contiguous)."""
    size = np.dtype(dtype).itemsize
    if a.dtype != dtype or a.ndim != 2 or a.strides[1] != size or a.strides[0] % size:
        raise ValueError(f"{what}: rows of contiguous {np.dtype(dtype)} expected, got {a.dtype} {a.strides}")
    return a.strides[0] // size


def _spaced(a: np.ndarray, what: str) -> int:
    """The stride in elements of the 1-d array ``a`` (a column of a bound field)."""
    if a.ndim != 1 or a.strides[0] % a.itemsize:
        raise ValueError(f"{what}: a 1-d array expected, got shape {a.shape} strides {a.strides}")
    return a.strides[0] // a.itemsize


class VectorKernel:
    """The C twin of a batched env's per-step bookkeeping, over that env's
    :class:`~.buffers.BatchBuffers` (views of the batch's memory, which stays put, and the env's
    own arrays, updated in place and never replaced: the C side holds their addresses) and
    :class:`~.buffers.BatchLayout`, with the env's contact-free ``bound`` and ``hand`` velocity
    (None where the env reads the velocity sensor)."""

    def __init__(
        self, buffers: BatchBuffers, layout: BatchLayout, bound: ContactFreeSteps, hand: HandVelocity | None
    ) -> None:
        self._lib = library()
        bf, lay = buffers, layout
        B = len(bf.state)
        left, hand_open, flags = bf.clear_left, bf.hand_open, bf.disable_flags
        if (
            left.dtype != np.int64
            or hand_open.dtype != np.bool_
            or flags.dtype != np.int32
            or not (left.flags.c_contiguous and hand_open.flags.c_contiguous and flags.flags.c_contiguous)
        ):
            raise ValueError("left (int64), hand_open (bool) and flags (int32) must be contiguous")
        for name in ("status", "steps", "needs_reset", "released", "ncon", "state", "saved", "saved_warnings"):
            if not getattr(bf, name).flags.c_contiguous:
                raise ValueError(f"{name} must be contiguous")
        if bf.status.dtype != np.int8 or bf.ncon.dtype != np.int32 or bf.steps.dtype != np.int64:
            raise ValueError("status (int8), ncon (int32) and steps (int64) expected")
        P = len(bound.pair_geom)
        rows = bound.pair_rows
        self._keep: list[np.ndarray] = []  # every array whose address the C side holds

        ptr = self._ptr

        xz, axis = bound.xz_cols, bound.axis_cols
        geom_xpos, geom_xmat, qvel = bf.geom_xpos, bf.geom_xmat, bf.qvel
        self._bound = _Bound(
            P=P,
            n_link2=bound.n_link2,
            ndof=len(bound.dofs),
            cx=ptr(xz[rows[:P]], np.int64),
            cz=ptr(xz[rows[P:]], np.int64),
            ax=ptr(axis[rows[:P]], np.int64),
            az=ptr(axis[rows[P:]], np.int64),
            dofs=ptr(bound.dofs, np.int64),
            bx=ptr(bound.pair_bar_xz[:P, 0], np.float64),
            bz=ptr(bound.pair_bar_xz[P:, 0], np.float64),
            half=ptr(bound.pair_half2[:P, 0], np.float64),
            gapc=ptr(bound.pair_gap_clearance[:, 0], np.float64),
            Lh=ptr(bound.pair_L_h, np.float64),
            accel=ptr(bound.pair_accel[:, 0], np.float64),
            v0=ptr(bound.pair_v0[:, 0], np.float64),
            far=float(bound.FAR),
            max_steps=float(bound.MAX_STEPS),
            sxp=_rows(geom_xpos.reshape(B, -1), "geom_xpos"),
            sxm=_rows(geom_xmat.reshape(B, -1), "geom_xmat"),
            sqv=_rows(qvel, "qvel"),
        )
        if len(bound.dofs) > 8:
            raise ValueError("the kernel bounds at most 8 joints")  # pragma: no cover
        self._b = ctypes.addressof(self._bound)
        self.B = B
        self.free = np.zeros(B, dtype=np.uint8)  # the last step's free envs
        self._redo = np.zeros(B, dtype=np.int64)
        self._n_free = np.zeros(1, dtype=np.int64)
        self._lists = np.zeros((4, B), dtype=np.int64)  # diverged, touching, released, ambiguous
        self._counts = np.zeros(4, dtype=np.int64)
        eq_grasp = bf.eq_active[:, lay.eq_grasp]
        self._keep.append(eq_grasp)
        self._pre = (
            left.ctypes.data,
            geom_xpos.ctypes.data,
            geom_xmat.ctypes.data,
            qvel.ctypes.data,
            hand_open.ctypes.data,
            eq_grasp.ctypes.data,
            _spaced(eq_grasp, "eq_active"),
            flags.ctypes.data,
            int(lay.free_flags),
            self.free.ctypes.data,
        )
        state, warn = bf.state, bf.warning_number
        if warn.dtype != np.int32 or warn.ndim != 2 or warn.strides[0] % 4 or warn.strides[1] % 4:
            raise ValueError(f"warning counters: int32 rows expected, got {warn.dtype} {warn.strides}")
        w_rows, w_elems = warn.strides[0] // 4, warn.strides[1] // 4
        self._save = (
            state.ctypes.data,
            bf.saved.ctypes.data,
            state.shape[1],
            warn.ctypes.data,
            w_rows,
            w_elems,
            bf.saved_warnings.ctypes.data,
            warn.shape[1],
        )
        saved_qvel = bf.saved_qvel
        self._post = (
            qvel.ctypes.data,
            saved_qvel.ctypes.data,
            _rows(saved_qvel, "saved_qvel"),
            float(lay.dqvel_max),
            self.free.ctypes.data,
            left.ctypes.data,
            flags.ctypes.data,
            int(lay.base_flags),
            self._redo.ctypes.data,
            self._n_free.ctypes.data,
        )
        self._xyz = (geom_xpos.ctypes.data, geom_xmat.ctypes.data, qvel.ctypes.data, hand_open.ctypes.data)
        ctrl = bf.ctrl
        self._ctrl = (ctrl.ctypes.data, _rows(ctrl, "ctrl"), ptr(lay.ctrl_max, np.float64))
        hand_site = bf.site_xpos[:, lay.hand_site]
        rear = bf.xpos[:, lay.rear_body]
        t = bf.time
        lists, counts = self._lists, self._counts
        contype, conaffinity = bf.contype, bf.conaffinity
        for name, a in (("geom_contype", contype), ("geom_conaffinity", conaffinity)):
            if a.dtype != np.int32 or not a.flags.c_contiguous or a.shape != contype.shape:
                raise ValueError(f"{name}: (B, ngeom) contiguous int32 expected, got {a.dtype} {a.shape}")
        if not bf.release_time.flags.c_contiguous or bf.release_time.dtype != np.float64:
            raise ValueError("release_time must be contiguous float64")
        self._detect_args = _Detect(
            bf.status.ctypes.data,
            RUNNING_CODE,
            warn.ctypes.data,
            w_rows,
            w_elems,
            bf.saved_warnings.ctypes.data,
            warn.shape[1],
            bf.ncon.ctypes.data,
            bf.released.ctypes.data,
            hand_site[:, 0].ctypes.data,
            hand_site[:, 2].ctypes.data,
            _spaced(hand_site[:, 0], "site_xpos"),
            rear[:, 0].ctypes.data,
            rear[:, 2].ctypes.data,
            _spaced(rear[:, 0], "xpos"),
            float(lay.release_distance_m),
            t.ctypes.data,
            _spaced(t, "time"),
            float(lay.late_time_s),
            lists[0].ctypes.data,
            counts[0:].ctypes.data,
            lists[1].ctypes.data,
            counts[1:].ctypes.data,
            lists[2].ctypes.data,
            counts[2:].ctypes.data,
            lists[3].ctypes.data,
            counts[3:].ctypes.data,
            bf.released.ctypes.data,
            bf.release_time.ctypes.data,
            hand_open.ctypes.data,
            left.ctypes.data,
            contype.ctypes.data,
            conaffinity.ctypes.data,
            contype.shape[1],
            len(lay.link2_geoms),
            ptr(lay.link2_geoms, np.int64),
            ptr(lay.link2_closed_contype, np.int32),
            ptr(lay.link2_closed_conaffinity, np.int32),
        )
        self._detect = ctypes.addressof(self._detect_args)
        self._end = (bf.status.ctypes.data, RUNNING_CODE, TIME_LIMIT_CODE, bf.steps.ctypes.data, float(lay.step_limit))
        self._needs_reset = bf.needs_reset.ctypes.data
        # the observation: state columns, bound-field columns, the buffers
        target = bf.xpos[:, lay.target_body]
        hv = bf.sensordata[:, lay.hand_velocity_cols[0] :]  # the sensor's x (column 0) and z (column 2)
        self._obs32 = np.zeros((B, 14), dtype=np.float32)
        obs64 = bf.obs64
        if obs64.shape != (B, 14) or not obs64.flags.c_contiguous:
            raise ValueError("the float64 observation buffer must be (B, 14) contiguous")
        if lay.hand_velocity_cols[1] - lay.hand_velocity_cols[0] != 2:
            raise ValueError("the velocity sensor's (x, z) columns expected 2 apart")  # pragma: no cover
        self._observe_args = _Observe(
            state.ctypes.data,
            state.shape[1],
            ptr(lay.obs_cols, np.int64),
            target[:, 0].ctypes.data,
            target[:, 2].ctypes.data,
            _spaced(target[:, 0], "xpos"),
            hand_site[:, 0].ctypes.data,
            hand_site[:, 2].ctypes.data,
            _spaced(hand_site[:, 0], "site_xpos"),
            hv[:, 0].ctypes.data,
            hv[:, 2].ctypes.data,
            _spaced(hv[:, 0], "sensordata"),
            float(lay.time_limit_s),
            obs64.ctypes.data,
            self._obs32.ctypes.data,
            *self._hand_velocity_args(bf, lay, hand),
        )
        self._observe = ctypes.addressof(self._observe_args)
        self._late = ctypes.c_int(0)
        self._late_ptr = ctypes.addressof(self._late)
        #: Whether :meth:`observe` may be used (the C library's sin and cos are numpy's).
        self.observes = trig_matches_numpy()
        #: Whether :meth:`reward_arg` may be used (swing_grasp's Gaussian reward, whose
        #: observation the kernel computes).
        self.rewards = self.observes and lay.gaussian_reward
        self._reward = (bf.status.ctypes.data, GRASPED_CODE, float(lay.reward_margin_m), float(lay.gaussian_scale))
        self._reward_out = np.zeros(B)
        self._reward_out_ptr = self._reward_out.ctypes.data
        self._distance = np.zeros(B)
        self._distance_ptr = self._distance.ctypes.data
        # buffers whose addresses are taken once (an array's .ctypes costs microseconds)
        self._action = np.zeros((B, 2))
        self._action_ptr = self._action.ctypes.data
        self._terminated, self._truncated = np.zeros(B, dtype=bool), np.zeros(B, dtype=bool)
        self._flags_out = (self._terminated.ctypes.data, self._truncated.ctypes.data)

    def _hand_velocity_args(self, bf: BatchBuffers, lay: BatchLayout, hand: HandVelocity | None) -> tuple:
        """observe_t's fields for hook2_tip's velocity: computed from the position stage
        (``hand``) or, where it is None, read from the sensor."""
        B = len(bf.state)
        cdof = bf.cdof.reshape(B, -1)
        if not np.shares_memory(cdof, bf.cdof):
            raise ValueError("cdof: the batch's rows expected")
        if hand is None:
            return (
                0,
                cdof.ctypes.data,
                _rows(cdof, "cdof"),
                0,
                None,
                int(lay.qvel_col),
                bf.site_xpos.ctypes.data,
                bf.subtree_com.ctypes.data,
                _rows(bf.subtree_com[:, 0], "subtree_com"),
            )
        site = bf.site_xpos[:, hand.site]
        com = bf.subtree_com[:, hand.root]
        return (
            1,
            cdof.ctypes.data,
            _rows(cdof, "cdof"),
            len(hand.dofs),
            self._ptr(hand.dofs, np.int64),
            int(lay.qvel_col),
            site.ctypes.data,
            com.ctypes.data,
            _rows(com, "subtree_com"),
        )

    def _ptr(self, a, dtype) -> int:
        """The address of ``a`` as a contiguous ``dtype`` array (a copy if need be), kept alive
        as long as the kernel (the C side holds it)."""
        a = np.ascontiguousarray(a, dtype=dtype)
        self._keep.append(a)
        return a.ctypes.data

    def actions(self, a: np.ndarray, stepping: np.ndarray | None = None) -> int:
        """Each stepping env's ctrl (``stepping``: (B,) uint8, None for all) from the (B, 2)
        float64 actions ``a`` (clipped to [-1, 1], times the supply), and -1; or, where any
        env's action is not finite, that env (ctrl untouched)."""
        np.copyto(self._action, a)
        return self._lib.vk_actions(self.B, _address(stepping), self._action_ptr, *self._ctrl)

    def prepare(self, stepping: np.ndarray | None) -> int:
        """Save the state and warning counters, then the bounds for the due envs and the free
        envs' flags; returns the number of free envs. ``stepping``: (B,) bool or uint8 of the
        envs this step moves, or None for all."""
        st = None if stepping is None else np.ascontiguousarray(stepping, dtype=np.uint8)
        return self._lib.vk_prepare(self._b, self.B, _address(st), *self._save, *self._pre)

    def detect(self, stepping: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
        """``_detect``'s flags at the new state: the live envs that diverged, that touch
        something (ncon > 0), that release (the hand beyond the release distance by a margin)
        and whose release numpy must decide (within it); and whether any env is late."""
        st = None if stepping is None else np.ascontiguousarray(stepping, dtype=np.uint8)
        late = self._lib.vk_detect(self.B, _address(st), self._detect)
        return self._detected(late)

    def _detected(self, late) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
        c = self._counts
        lists = self._lists
        return (
            lists[0, : c[0]].copy(),
            lists[1, : c[1]].copy(),
            lists[2, : c[2]].copy(),
            lists[3, : c[3]].copy(),
            bool(late),
        )

    def end(self, stepping: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """At the end of a step (of the ``stepping`` envs, (B,) uint8, None for all): their
        step counts and every env's needs_reset updated; returns (terminated, truncated),
        (B,) bool arrays of their own (False for the envs that did not step)."""
        self._lib.vk_end(self.B, _address(stepping), *self._end, *self._flags_out, self._needs_reset)
        return self._terminated.copy(), self._truncated.copy()

    def observe(self) -> np.ndarray:
        """The env's ``observe`` in C: its float64 buffer filled, and a (B, 14) float32 copy
        returned (only where :attr:`observes`)."""
        self._lib.vk_observe(self.B, self._observe)
        return self._obs32.copy()

    def reward_arg(self, distance: np.ndarray) -> np.ndarray:
        """The reward's exponent per env from each env's (B,) ``distance`` in m, hook2_tip to
        bar_target (numpy's, the task's dot product: ``row_norms`` of the observation's
        hand_to_target), and the statuses: ``np.exp`` of it is the task's reward (only where
        :attr:`rewards`). Returns the kernel's own buffer, overwritten by the next call."""
        np.copyto(self._distance, distance)
        self._lib.vk_reward_arg(self.B, self._distance_ptr, *self._reward, self._reward_out_ptr)
        return self._reward_out

    def copy_observation(self) -> np.ndarray:
        """The float32 observation :meth:`post` computed, as a (B, 14) array of its own."""
        return self._obs32.copy()

    def post(self, observe: bool, stepping: np.ndarray | None = None):
        """After a substep (of the ``stepping`` envs, (B,) uint8, None for all), in one pass:
        the bound's check (flags back to base), then, if no env is to be redone, :meth:`detect`
        and, with ``observe``, :meth:`observe`. Returns (the envs to redo, the free steps that
        stand, the detection; None if there are envs to redo: detect and observe are then to
        be called after the redo)."""
        n = self._lib.vk_post(
            self._b, self.B, _address(stepping), *self._post, self._detect, self._observe, int(observe), self._late_ptr
        )
        if n:
            return self._redo[:n].copy(), int(self._n_free[0]), None
        return self._redo[:0], int(self._n_free[0]), self._detected(self._late.value)

    def clear_steps(self, ids: np.ndarray | None = None) -> np.ndarray:
        """``ContactFreeSteps.clear_steps`` at the buffers' current state, for ``ids`` (default
        all): (n,) int64."""
        ids = np.arange(self.B, dtype=np.int64) if ids is None else np.ascontiguousarray(ids, dtype=np.int64)
        out = np.empty(len(ids), dtype=np.int64)
        self._lib.cf_clear_steps(self._b, len(ids), ids.ctypes.data, *self._xyz, out.ctypes.data)
        return out


__all__ = ["EXTENSION", "SOURCE", "VectorKernel", "available", "library", "trig_matches_numpy", "unavailable_reason"]
