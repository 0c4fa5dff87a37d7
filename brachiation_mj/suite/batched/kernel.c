/* The batched environment's per-step bookkeeping, in C.

   The same computations as the numpy path of brachiation_mj/suite/batched/ (the
   specification): ContactFreeSteps.clear_steps (contact_bound.py) and
   BrachiationVectorEnv._contact_free_step (env.py; the contact-free bound), the actions' check
   and clipping, the detection flags of _detect, the observation, the reward's exponent from
   numpy's distances, and the episode bookkeeping at the end of step; each a loop over the envs
   instead of a few numpy calls of a few microseconds each. The release distance is compared
   with a margin, and envs within it are left to numpy's exact test.

   Built with the package (setup.py) as the extension module brachiation_mj.suite.batched.kernel_c:
   a plain C library whose PyInit_kernel_c makes an empty module, so that setuptools builds,
   names and installs it as any extension; brachiation_mj/suite/batched/kernel.py loads it with
   ctypes and fills bound_t from a ContactFreeSteps. Units: m, s, rad. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>   /* first, as Python requires: it sets _GNU_SOURCE (glibc's sincos) */
#include <math.h>
#include <stdint.h>

/* sin and cos of x: glibc's sincos computes both as its sin and cos do (the loader checks the
   values against numpy's either way). */
static inline void sin_cos(double x, double *s, double *c)
{
#if defined(__GLIBC__)
    sincos(x, s, c);
#else
    *s = sin(x);
    *c = cos(x);
#endif
}

typedef struct {
    int P;            /* pairable (geom, bar) pairs; link 2's first */
    int n_link2;      /* pairs of link 2 (no collision while its hand is open) */
    int ndof;         /* joints of the bound (all the model's dofs) */
    const int64_t *cx, *cz;   /* per pair: geom_xpos columns of the geom centre's x, z */
    const int64_t *ax, *az;   /* per pair: geom_xmat columns of the geom's local z axis, x and z */
    const int64_t *dofs;      /* qvel column of each joint of Lh's rows */
    const double *bx, *bz;    /* per pair: the bar's x, z */
    const double *half;       /* per pair: the capsule's half length */
    const double *gapc;       /* per pair: radii + touch gap + clearance */
    const double *Lh;         /* (P, ndof): h * L_jg, the reach of joint j times the step */
    const double *accel;      /* per pair: h^2 QDD_MAX sum_j L_jg */
    const double *v0;         /* per pair: accel / 2 */
    double far;               /* half margin of a pair that cannot collide (m) */
    double max_steps;         /* the most steps one bound covers */
    int sxp, sxm, sqv;        /* row strides (in doubles) of geom_xpos, geom_xmat, qvel */
} bound_t;

/* clear_steps of one env: how many next steps (0 to max_steps) cannot bring a geom within
   the touch gap of a bar (the quadratic's positive root, min over the pairs). */
static int64_t env_clear_steps(const bound_t *b, const double *xp, const double *xm,
                               const double *qv, int open_)
{
    double kmin = INFINITY, aq[8];
    int nan = 0;
    for (int j = 0; j < b->ndof; j++) aq[j] = fabs(qv[b->dofs[j]]);
    for (int p = 0; p < b->P; p++) {
        double m;
        if (open_ && p < b->n_link2) {
            m = 2.0 * b->far;
        } else {
            double ux = b->bx[p] - xp[b->cx[p]], uz = b->bz[p] - xp[b->cz[p]];
            double hx = xm[b->ax[p]] * b->half[p], hz = xm[b->az[p]] * b->half[p];
            double ab2 = hx * hx + hz * hz;
            double t = (ux * hx + uz * hz) / (ab2 > 1e-300 ? ab2 : 1e-300);
            t = t < -1.0 ? -1.0 : (t > 1.0 ? 1.0 : t);   /* the segment's nearest point */
            double dx = ux - hx * t, dz = uz - hz * t;
            m = sqrt(dx * dx + dz * dz) - b->gapc[p];
            if (m < 0.0) m = 0.0;                         /* within the margin already: k = 0 */
        }
        double v = b->v0[p];
        for (int j = 0; j < b->ndof; j++) v += b->Lh[p * b->ndof + j] * aq[j];
        double k = m / (sqrt(v * v + b->accel[p] * m) + v);
        if (k != k) nan = 1;
        else if (k < kmin) kmin = k;
    }
    if (nan) return 0;                                    /* a NaN state: no bound */
    double k = kmin - 1e-9;                               /* strictly below the root */
    if (!(k > 0.0)) return 0;
    if (k > b->max_steps) k = b->max_steps;
    return (int64_t)k;
}

/* Before the step: the bound of each due env (left == 0, stepping), then free = left > 0,
   grasp equality off, stepping; free envs get free_flags. stepping may be NULL (all step).
   Returns the number of free envs. */
static int cf_prepare(const bound_t *b, int B, const uint8_t *stepping, int64_t *left,
               const double *xpos, const double *xmat, const double *qvel,
               const uint8_t *hand_open, const double *eq_grasp, int s_eq,
               int32_t *flags, int32_t free_flags, uint8_t *free_)
{
    int n = 0;
    for (int i = 0; i < B; i++) {
        int st = stepping ? stepping[i] != 0 : 1;
        if (left[i] == 0 && st)
            left[i] = env_clear_steps(b, xpos + (int64_t)i * b->sxp, xmat + (int64_t)i * b->sxm,
                                      qvel + (int64_t)i * b->sqv, hand_open[i] != 0);
        int f = st && left[i] > 0 && eq_grasp[(int64_t)i * s_eq] == 0.0;
        free_[i] = (uint8_t)f;
        if (f) {
            flags[i] = free_flags;
            n++;
        }
    }
    return n;
}

/* After the step, for one free env i: the bound's check (no joint velocity changed by more
   than dqmax; NaN fails). Held: its bound counts the step (returns 1). Not: it is to be stepped
   again from its saved state with contacts, its bound dropped (returns 0). */
static inline int env_finish(const bound_t *b, int64_t i, const double *qvel, const double *qvel0, int s0,
                             double dqmax, uint8_t *free_, int64_t *left)
{
    for (int j = 0; j < b->ndof; j++) {
        double d = fabs(qvel[i * b->sqv + j] - qvel0[i * s0 + j]);
        if (!(d <= dqmax)) {
            free_[i] = 0;
            left[i] = 0;
            return 0;
        }
    }
    left[i] -= 1;
    return 1;
}

/* clear_steps alone for the envs ids (n of them; the tests compare it with numpy's). */
void cf_clear_steps(const bound_t *b, int n, const int64_t *ids, const double *xpos,
                    const double *xmat, const double *qvel, const uint8_t *hand_open, int64_t *out)
{
    for (int r = 0; r < n; r++) {
        int64_t i = ids[r];
        out[r] = env_clear_steps(b, xpos + i * b->sxp, xmat + i * b->sxm, qvel + i * b->sqv,
                                 hand_open[i] != 0);
    }
}

/* The actions of a step: -1 and ctrl = clip(a, -1, 1) * ctrl_max of each stepping env
   (stepping NULL: all) if every env's action is finite, else the first env whose action is not
   (ctrl untouched). a: (B, 2) contiguous. */
int vk_actions(int B, const uint8_t *stepping, const double *a, double *ctrl, int s_ctrl,
               const double *ctrl_max)
{
    for (int i = 0; i < 2 * B; i++)
        if (!isfinite(a[i])) return i / 2;
    for (int i = 0; i < B; i++)
        for (int j = 0; j < 2 && (!stepping || stepping[i]); j++) {
            double x = a[2 * i + j];
            x = x < -1.0 ? -1.0 : x;      /* np.maximum(a, -1.0) */
            x = x > 1.0 ? 1.0 : x;        /* np.minimum(., 1.0) */
            ctrl[(int64_t)i * s_ctrl + j] = x * ctrl_max[j];
        }
    return -1;
}

/* Before each substep: the state and warning counters saved (restored on divergence and for a
   redo), then cf_prepare. state and saved: (B, n_state) contiguous, whole rows (a step that
   diverges ends in MuJoCo's mj_resetData, which also clears the controls); warn: rows of n_warn
   int32 spaced s_warn; saved_warn: (B, n_warn) contiguous. */
int vk_prepare(const bound_t *b, int B, const uint8_t *stepping, const double *state, double *saved,
               int n_state, const int32_t *warn, int s_warn, int e_warn, int32_t *saved_warn, int n_warn,
               int64_t *left, const double *xpos, const double *xmat, const double *qvel,
               const uint8_t *hand_open, const double *eq_grasp, int s_eq,
               int32_t *flags, int32_t free_flags, uint8_t *free_)
{
    for (int64_t k = 0; k < (int64_t)B * n_state; k++) saved[k] = state[k];
    for (int i = 0; i < B; i++)
        for (int j = 0; j < n_warn; j++) saved_warn[(int64_t)i * n_warn + j] = warn[(int64_t)i * s_warn + (int64_t)j * e_warn];
    return cf_prepare(b, B, stepping, left, xpos, xmat, qvel, hand_open, eq_grasp, s_eq, flags,
                      free_flags, free_);
}

/* The detection flags of _detect, after the substep (and its redos). live = stepping and
   status == running. Lists (indices, ascending): diverged (live, a warning counter rose),
   touching (live, not diverged, ncon > 0), released (live, not diverged, not yet released, the
   hand farther than release_m from bar_rear's axis by a margin of 1e-12 relative, and
   touching: numpy checks its contacts first; one that touches nothing is released here,
   env_release) and ambiguous (the same but within the margin: numpy decides). late: whether any env's time >=
   late_s. hx, hz: hook2_tip's x, z (spaced s_h); rx, rz: bar_rear's (s_r). */
typedef struct {
    const int8_t *status;
    int8_t running;
    const int32_t *warn;
    int s_warn, e_warn;
    const int32_t *saved_warn;
    int n_warn;
    const int32_t *ncon;
    const uint8_t *released;
    const double *hx, *hz;
    int s_h;
    const double *rx, *rz;
    int s_r;
    double release_m;
    const double *t;
    int s_t;
    double late_s;
    int64_t *diverged, *n_div, *touching, *n_touch, *release, *n_rel, *ambiguous, *n_amb;
    /* _release of an env without contacts (ncon == 0): done here */
    uint8_t *released_w;          /* = released */
    double *release_time;         /* (B,) contiguous */
    uint8_t *hand_open;           /* (B,) */
    int64_t *left;                /* (B,) the contact-free bound's steps left */
    int32_t *contype, *conaffinity;   /* (B, s_geom) per-env collision filters */
    int s_geom;
    int n_link2;                  /* link 2's geoms: their ids and closed filters */
    const int64_t *link2;
    const int32_t *closed_contype, *closed_conaffinity;
} detect_t;

/* _release of env i: the hook lets go of bar_rear now (released, its time), closes again and
   collides (link 2's filters back to the closed hand's), its contact-free bound to compute anew. */
static inline void env_release(const detect_t *d, int64_t i)
{
    d->released_w[i] = 1;
    d->release_time[i] = d->t[i * d->s_t];
    d->hand_open[i] = 0;
    for (int g = 0; g < d->n_link2; g++) {
        d->contype[i * d->s_geom + d->link2[g]] = d->closed_contype[g];
        d->conaffinity[i * d->s_geom + d->link2[g]] = d->closed_conaffinity[g];
    }
    d->left[i] = 0;
}

static inline void env_detect(const detect_t *d, int i, int st, double hi, double lo, int release_here,
                              int64_t *nd, int64_t *nt, int64_t *nr, int64_t *na, int *late)
{
    if (d->t[(int64_t)i * d->s_t] >= d->late_s) *late = 1;
    if (!(st && d->status[i] == d->running)) return;
    for (int j = 0; j < d->n_warn; j++)
        if (d->warn[(int64_t)i * d->s_warn + (int64_t)j * d->e_warn] > d->saved_warn[(int64_t)i * d->n_warn + j]) {
            d->diverged[(*nd)++] = i;
            return;
        }
    int touching = d->ncon[i] > 0;
    if (touching) d->touching[(*nt)++] = i;
    if (!d->released[i]) {
        double dx = d->rx[(int64_t)i * d->s_r] - d->hx[(int64_t)i * d->s_h];
        double dz = d->rz[(int64_t)i * d->s_r] - d->hz[(int64_t)i * d->s_h];
        double d2 = dx * dx + dz * dz;
        if (d2 > hi) {
            if (touching || !release_here) d->release[(*nr)++] = i;  /* numpy: after the contact check */
            else env_release(d, i);
        }
        else if (d2 >= lo) d->ambiguous[(*na)++] = i;   /* NaN: neither (numpy: no release) */
    }
}

int vk_detect(int B, const uint8_t *stepping, const detect_t *d)
{
    int64_t nd = 0, nt = 0, nr = 0, na = 0;
    int late = 0;
    double r2 = d->release_m * d->release_m, hi = r2 * (1.0 + 1e-12), lo = r2 * (1.0 - 1e-12);
    for (int i = 0; i < B; i++)
        env_detect(d, i, stepping ? stepping[i] != 0 : 1, hi, lo, 1, &nd, &nt, &nr, &na, &late);
    *d->n_div = nd; *d->n_touch = nt; *d->n_rel = nr; *d->n_amb = na;
    return late;
}

/* The end of a step: for each stepping env (stepping NULL: all) steps += 1, truncated =
   steps >= step_limit, terminated = ended (status neither running nor time_limit) and not
   truncated; needs_reset = either (all false for the envs that did not step). */
void vk_end(int B, const uint8_t *stepping, const int8_t *status, int8_t running, int8_t time_limit,
            int64_t *steps, double step_limit, uint8_t *terminated, uint8_t *truncated, uint8_t *needs_reset)
{
    for (int i = 0; i < B; i++) {
        if (stepping && !stepping[i]) {
            terminated[i] = truncated[i] = needs_reset[i] = 0;
            continue;
        }
        steps[i] += 1;
        int tr = (double)steps[i] >= step_limit;
        int ended = status[i] != running && status[i] != time_limit;
        truncated[i] = (uint8_t)tr;
        terminated[i] = (uint8_t)(ended && !tr);
        needs_reset[i] = (uint8_t)(tr || (ended && !tr));
    }
}

/* sin and cos of n values with the C library's functions (the loader compares them with
   numpy's before vk_observe is used). */
void vk_sincos(int64_t n, const double *x, double *s, double *c)
{
    for (int64_t k = 0; k < n; k++) sin_cos(x[k], s + k, c + k);
}

/* The observation of every env from its state row and the bound fields, as the numpy
   BrachiationVectorEnv.observe: sin(theta1..3), cos(theta1..3), their velocities, bar_target - hook2_tip (x, z),
   hook2_tip's velocity (x, z), time_limit - time; in float64 (obs64, (B, 14) contiguous, which
   the reward reads) and cast to float32 (obs32). cols: the state columns of theta1..3, their
   velocities and the time. The other inputs are columns of bound fields (rows spaced). */
typedef struct {
    const double *state;
    int n_state;
    const int64_t *cols;
    const double *tx, *tz;
    int s_t;
    const double *hx, *hz;
    int s_h;
    const double *vx, *vz;
    int s_v;
    double time_limit;
    double *obs64;
    float *obs32;
    /* hook2_tip's velocity computed from position-stage fields (computed != 0; else vx, vz are
       the sensor's), as HandVelocity.compute: cdof rows (s_cdof doubles apart) of the chain's
       n_chain dofs, qvel (state rows, at qvel_col), the site's xyz (sx, s_h apart: site_xpos)
       and the root's subtree_com xyz (cx, s_c apart) */
    int computed;
    const double *cdof;
    int s_cdof;
    int n_chain;
    const int64_t *chain;
    int qvel_col;
    const double *sx;
    const double *cx;
    int s_c;
} observe_t;

/* HandVelocity.compute for env i: the same operations in the same order (no contraction:
   -ffp-contract=off). */
static inline void hand_velocity(const observe_t *b, int64_t i, double *vx, double *vz)
{
    const double *c0 = b->cdof + i * b->s_cdof, *row = b->state + i * b->n_state + b->qvel_col;
    double ang[3] = {0.0, 0.0, 0.0}, lin[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < b->n_chain; k++) {
        const double *c = c0 + 6 * b->chain[k];
        double q = row[b->chain[k]];
        for (int j = 0; j < 3; j++) {
            ang[j] = ang[j] + c[j] * q;
            lin[j] = lin[j] + c[3 + j] * q;
        }
    }
    const double *site = b->sx + i * b->s_h, *com = b->cx + i * b->s_c;
    double dif[3] = {site[0] - com[0], site[1] - com[1], site[2] - com[2]};
    double cx = dif[1] * ang[2] - dif[2] * ang[1];
    double cz = dif[0] * ang[1] - dif[1] * ang[0];
    *vx = lin[0] - cx;
    *vz = lin[2] - cz;
}

static inline void env_observe(const observe_t *b, int i)
{
    const double *row = b->state + (int64_t)i * b->n_state;
    double *o = b->obs64 + (int64_t)i * 14;
    for (int j = 0; j < 3; j++) {
        sin_cos(row[b->cols[j]], o + j, o + 3 + j);
        o[6 + j] = row[b->cols[3 + j]];
    }
    o[9] = b->tx[(int64_t)i * b->s_t] - b->hx[(int64_t)i * b->s_h];
    o[10] = b->tz[(int64_t)i * b->s_t] - b->hz[(int64_t)i * b->s_h];
    if (b->computed) {
        hand_velocity(b, i, o + 11, o + 12);
    } else {
        o[11] = b->vx[(int64_t)i * b->s_v];
        o[12] = b->vz[(int64_t)i * b->s_v];
    }
    o[13] = b->time_limit - row[b->cols[6]];
    float *f = b->obs32 + (int64_t)i * 14;
    for (int j = 0; j < 14; j++) f[j] = (float)o[j];
}

void vk_observe(int B, const observe_t *b)
{
    for (int i = 0; i < B; i++) env_observe(b, i);
}

/* After a substep (of the stepping envs; NULL: all): env_finish, vk_detect and (observe != 0)
   vk_observe (of every env) in one pass over the envs, each env's rows read once. Returns the number of envs to redo: if any, the
   detection and observation are to be done again after the redo (vk_detect, vk_observe); else
   *late is vk_detect's result. */
int vk_post(const bound_t *b, int B, const uint8_t *stepping, const double *qvel, const double *qvel0, int s0, double dqmax,
            uint8_t *free_, int64_t *left, int32_t *flags, int32_t base_flags, int64_t *redo,
            int64_t *n_free, const detect_t *d, const observe_t *o, int observe, int *late)
{
    int nr_redo = 0;
    int64_t nf = 0, nd = 0, nt = 0, nr = 0, na = 0;
    int lt = 0;
    double r2 = d->release_m * d->release_m, hi = r2 * (1.0 + 1e-12), lo = r2 * (1.0 - 1e-12);
    for (int i = 0; i < B; i++) {
        int again = 0;
        if (free_[i]) {
            if (env_finish(b, i, qvel, qvel0, s0, dqmax, free_, left)) nf++;
            else {
                redo[nr_redo++] = i;
                again = 1;
            }
        }
        flags[i] = base_flags;   /* back to the base flags (a redo steps with contacts) */
        /* an env to redo is not released here: after its redo, vk_detect decides */
        env_detect(d, i, stepping ? stepping[i] != 0 : 1, hi, lo, !again, &nd, &nt, &nr, &na, &lt);
        if (observe) env_observe(o, i);
    }
    *n_free = nf;
    *d->n_div = nd; *d->n_touch = nt; *d->n_rel = nr; *d->n_amb = na;
    *late = lt;
    return nr_redo;
}

/* The reward's exponent of each env, for numpy's exp (whose float64 values are the task's, and
   not always the C library's): the task's get_reward -0.5 * x ** 2 with x = distance / margin *
   scale, and 0 (exp: 1) on the grasp or at distance 0. distance: (B,) contiguous, numpy's
   sqrt(v . v) of each env's hand_to_target (the task's dot product is numpy's BLAS call, so it is
   computed there). x ** 2 of a numpy scalar is C pow(x, 2), called through a pointer so that the
   compiler cannot turn it into x * x (which differs in the last bit for about 1 value in 2,000). */
static double (*volatile pow_fn)(double, double) = pow;

void vk_reward_arg(int B, const double *distance, const int8_t *status, int8_t grasped, double margin,
                   double scale, double *arg)
{
    double (*p)(double, double) = pow_fn;
    for (int64_t i = 0; i < B; i++) {
        double d = distance[i];
        if (status[i] == grasped || d == 0.0) {
            arg[i] = 0.0;
            continue;
        }
        double x = d / margin;
        x *= scale;
        arg[i] = p(x, 2.0) * -0.5;
    }
}

/* The SHA-256 of this file's bytes, compiled in by setup.py (the loader compares it with the
   kernel.c beside it: a library built from another version is not used). */
#ifndef KERNEL_SOURCE_SHA256
#define KERNEL_SOURCE_SHA256 ""
#endif
const char *vk_source_sha256(void)
{
    return KERNEL_SOURCE_SHA256;
}

/* The extension module's entry point: an empty module. The functions above are called through
   ctypes (brachiation_mj/suite/batched/kernel.py), not through Python's C API. */
static struct PyModuleDef kernel_c_module = {
    PyModuleDef_HEAD_INIT, "kernel_c",
    "The batched environment's C kernel: a library loaded with ctypes (brachiation_mj.suite.batched.kernel).",
    0, NULL, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit_kernel_c(void)
{
    return PyModule_Create(&kernel_c_module);
}
