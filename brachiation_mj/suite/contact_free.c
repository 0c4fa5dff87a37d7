/* The batched environment's contact-free bound and its bookkeeping, in C.

   The same computation as brachiation_mj/suite/vector.py: _ContactFreeSteps.clear_steps and
   BrachiationVectorEnv._contact_free_step (numpy), one loop over the envs instead of some
   forty numpy calls a step. Loaded by brachiation_mj/suite/contact_free_c.py (ctypes), which
   fills bound_t from a _ContactFreeSteps. Units: m, s, rad. */

#include <math.h>
#include <stdint.h>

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
int cf_prepare(const bound_t *b, int B, const uint8_t *stepping, int64_t *left,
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

/* After the step: the bound's check (no joint velocity changed by more than dqmax; NaN fails).
   A free env that fails it is listed in redo (to step again from its saved state with
   contacts), its bound dropped; the others' bounds count the step. Every env's flags go back
   to base_flags. Returns the number of envs to redo; *n_free the free steps that stand. */
int cf_finish(const bound_t *b, int B, const double *qvel, const double *qvel0, int s0,
              double dqmax, uint8_t *free_, int64_t *left, int32_t *flags, int32_t base_flags,
              int64_t *redo, int64_t *n_free)
{
    int nr = 0;
    int64_t nf = 0;
    for (int i = 0; i < B; i++) {
        if (free_[i]) {
            int held = 1;
            for (int j = 0; j < b->ndof; j++) {
                double d = fabs(qvel[(int64_t)i * b->sqv + j] - qvel0[(int64_t)i * s0 + j]);
                if (!(d <= dqmax)) held = 0;
            }
            if (held) {
                left[i] -= 1;
                nf++;
            } else {
                redo[nr++] = i;
                free_[i] = 0;
                left[i] = 0;
            }
        }
        flags[i] = base_flags;
    }
    *n_free = nf;
    return nr;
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
