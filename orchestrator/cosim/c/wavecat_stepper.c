/*
 * wavecat stepping kernel: runs the master's precomputed plan (orchestrator/master.py, _Direct)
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

/* Base steps k0 .. k0 + n - 1; phase p runs ops[phase_start[p] .. phase_start[p + 1]).
   Recording: after base step k, if (k + 1) is a multiple of rec_every or equals k_total, row
   *n_rows of rows (stride doubles) gets the time t0 + (k + 1) base in column 0 and the values of
   the n_rec fmi2GetReal operations rec[] in the columns rec[r].route_pos[0 .. n - 1].
   Returns 0, an FMI status above fmi2Warning, or -1 for a non-finite output; then *fail_step
   and *fail_op tell where (a recording operation r is reported as fail_op = -1 - r). */
__attribute__((visibility("default"))) int ws_run(const ws_op *ops, const int *phase_start, int n_phases,
                                                  long k0, long n, double t0, double base, const ws_op *rec,
                                                  int n_rec, long rec_every, long k_total, double *rows,
                                                  long stride, long *n_rows, long *fail_step, int *fail_op) {
    for (long k = k0; k < k0 + n; ++k) {
        const int p = (int)(k % n_phases);
        const double t = t0 + (double)k * base;
        for (int j = phase_start[p]; j < phase_start[p + 1]; ++j) {
            const ws_op *op = &ops[j];
            int st;
            if (op->kind == 0) {
                st = ((get_fn)op->fn)(op->component, op->vr, op->n, op->buf);
                if (st <= 1)
                    for (size_t i = 0; i < op->n; ++i)
                        if (!isfinite(op->buf[i])) {
                            st = -1;
                            break;
                        }
            } else if (op->kind == 1) {
                for (int r = 0; r < op->n_route; ++r) op->buf[op->route_pos[r]] = *op->route_src[r];
                st = ((set_fn)op->fn)(op->component, op->vr, op->n, op->buf);
            } else {
                st = ((step_fn)op->fn)(op->component, t, op->h, 1);
            }
            if (st > 1 || st < 0) {
                *fail_step = k;
                *fail_op = j;
                return st;
            }
        }
        if (n_rec > 0 && ((k + 1) % rec_every == 0 || k + 1 == k_total)) {
            double *row = rows + (*n_rows) * stride;
            row[0] = t0 + (double)(k + 1) * base;
            for (int r = 0; r < n_rec; ++r) {
                const ws_op *op = &rec[r];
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
                    *fail_step = k + 1;
                    *fail_op = -1 - r;
                    return st;
                }
            }
            ++*n_rows;
        }
    }
    return 0;
}
