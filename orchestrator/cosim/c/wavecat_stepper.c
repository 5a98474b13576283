/*
 * wavecat stepping kernel: runs the master's precomputed plan (orchestrator/cosim/algorithm.py, kernel.py)
 * with direct calls of the FMUs' fmi2GetReal / fmi2SetReal / fmi2DoStep, without Python between
 * the calls. It performs the same calls, in the same order, with the same arguments as the Python
 * loop, so results are bit-identical to it. The time of base step k is t0 + k * base, computed
 * in double exactly as in Python.
 */
#include <math.h>
#include <stddef.h>

typedef int (*get_fn)(void *, const unsigned *, size_t, double *);
typedef int (*set_fn)(void *, const unsigned *, size_t, const double *);
typedef int (*step_fn)(void *, double, double, int);

typedef struct {
    int kind;                 /* 0: fmi2GetReal, 1: fmi2SetReal, 2: fmi2DoStep */
    int tag;                  /* the caller's index of this operation, for error reports */
    void *fn;
    void *component;
    const unsigned *vr;
    size_t n;
    double *buf;
    int n_route;              /* set: values gathered into buf before the call */
    const int *route_pos;     /* positions in buf */
    double *const *route_src; /* addresses of the source values */
    double h;                 /* step: communication step size */
} ws_op;

/* What a recording does (a plan of wavecat.orchestrator.cosim.observer): copy n_copy values that a
   leading get of the phase has just fetched (copy_src[i] into column copy_col[i]), and fetch the other
   columns with the n_fetch fmi2GetReal operations fetch[] (into the columns fetch[r].route_pos[...]). */
typedef struct {
    int n_copy;
    const int *copy_col;
    double *const *copy_src;
    int n_fetch;
    const ws_op *fetch;
} ws_rec;

static int run_op(const ws_op *op, double t) {
    int st;
    if (op->kind == 0) {
        st = ((get_fn)op->fn)(op->component, op->vr, op->n, op->buf);
        if (st <= 1)
            for (size_t i = 0; i < op->n; ++i)
                if (!isfinite(op->buf[i])) return -1;
    } else if (op->kind == 1) {
        for (int r = 0; r < op->n_route; ++r) op->buf[op->route_pos[r]] = *op->route_src[r];
        st = ((set_fn)op->fn)(op->component, op->vr, op->n, op->buf);
    } else {
        st = ((step_fn)op->fn)(op->component, t, op->h, 1);
    }
    return st;
}

/* One row at time t: row[0] = t, then the plan's copies and fetches; 0, or the failing fetch's status
   with *fail_op = -1 - r. */
static int record(const ws_rec *plan, double t, double *row, int *fail_op) {
    row[0] = t;
    for (int i = 0; i < plan->n_copy; ++i) row[plan->copy_col[i]] = *plan->copy_src[i];
    for (int r = 0; r < plan->n_fetch; ++r) {
        const ws_op *op = &plan->fetch[r];
        int st = ((get_fn)op->fn)(op->component, op->vr, op->n, op->buf);
        if (st <= 1)
            for (size_t i = 0; i < op->n; ++i) {
                if (!isfinite(op->buf[i])) {
                    st = -1;
                    break;
                }
                row[op->route_pos[i]] = op->buf[i];
            }
        if (st > 1 || st < 0) {
            *fail_op = -1 - r;
            return st;
        }
    }
    return 0;
}

/* Base steps k0 .. k0 + n - 1; phase p runs ops[phase_start[p] .. phase_start[p + 1]), of which the
   first phase_lead[p] are its leading gets (before any set of the phase).
   Recording (rows != NULL): the row of time t_k = t0 + k base, for k0 < k < k0 + n with k a multiple of
   rec_every, is taken after the leading gets of phase k mod n_phases with the plan rec[that phase];
   the row of k0 + n, if it is a multiple of rec_every or equals k_total, after the last step with
   rec[n_phases] (every column fetched). Each row goes to row *n_rows of rows (stride doubles).
   Returns 0, an FMI status above fmi2Warning, or -1 for a non-finite output; then *fail_step and
   *fail_op tell where (a recording fetch r is reported as fail_op = -1 - r, at the row's step). */
__attribute__((visibility("default"))) int ws_run(const ws_op *ops, const int *phase_start, const int *phase_lead,
                                                  int n_phases, long k0, long n, double t0, double base,
                                                  const ws_rec *rec, long rec_every, long k_total, double *rows,
                                                  long stride, long *n_rows, long *fail_step, int *fail_op) {
    for (long k = k0; k < k0 + n; ++k) {
        const int p = (int)(k % n_phases);
        const double t = t0 + (double)k * base;
        const int lead_end = phase_start[p] + phase_lead[p];
        for (int j = phase_start[p]; j < phase_start[p + 1]; ++j) {
            if (j == lead_end && rows != NULL && k > k0 && k % rec_every == 0) {
                int st = record(&rec[p], t, rows + (*n_rows) * stride, fail_op);
                if (st != 0) {
                    *fail_step = k;
                    return st;
                }
                ++*n_rows;
            }
            int st = run_op(&ops[j], t);
            if (st > 1 || st < 0) {
                *fail_step = k;
                *fail_op = j;
                return st;
            }
        }
    }
    const long k_end = k0 + n;
    if (rows != NULL && (k_end % rec_every == 0 || k_end == k_total)) {
        int st = record(&rec[n_phases], t0 + (double)k_end * base, rows + (*n_rows) * stride, fail_op);
        if (st != 0) {
            *fail_step = k_end;
            return st;
        }
        ++*n_rows;
    }
    return 0;
}
