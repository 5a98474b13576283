/*
 * wavecat FMI 2.0 bridge: values and steps.
 *
 * Arguments are checked before Python sees them: NULL arrays, Booleans other than
 * fmi2True/fmi2False, strings that are not UTF-8, doStep's communication point (finite) and step
 * size (finite, > 0), and a defined stop time (a step past it is fmi2Error, as FMI 2.0 requires).
 * A communication point that is not the FMU's current time is fmi2Warning, logged once per
 * instance: FMI 2.0 lets the master choose its points (Ecos, for one, hands decimated components
 * the base step), so the FMU steps from its own state and takes the master's time. A getter's
 * value that is not finite, or does not fit its FMI type, is fmi2Error naming the variable.
 */
#include "bridge.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "common/wavecat_util.h"

typedef struct {
    const fmi2ValueReference *vr;
    size_t n;
    const void *in; /* set*: the host's values */
    void *out;      /* get*: where the values go */
    MethodId method;
} Values;

/* The slave's list of n values for v->vr (NULL and -1/-2 in *rc if there is none); needs the GIL. */
static PyObject *fetch(Inst *c, const Values *v, int *rc) {
    PyObject *list = vr_list(v->vr, v->n);
    PyObject *r = list ? PyObject_CallOneArg(c->m[v->method], list) : NULL;
    Py_XDECREF(list);
    *rc = -1;
    if (!r) return NULL;
    drain_queue(c);
    if (c->log.worst >= fmi2Error) { /* the slave rejected the request (logged) */
        *rc = -2;
    } else if (!PyList_Check(r) || (size_t)PyList_GET_SIZE(r) != v->n) {
        logf_(c, fmi2Error, "%s: %s returned no list of %zu values", c->name, METHOD_NAMES[v->method], v->n);
        *rc = -2;
    } else {
        *rc = 0;
        return r;
    }
    Py_DECREF(r);
    return NULL;
}

/* The slave's setter with the value list `vals` (a new reference, consumed); needs the GIL. */
static int store(Inst *c, const Values *v, PyObject *vals) {
    PyObject *vrs = vals ? vr_list(v->vr, v->n) : NULL;
    PyObject *r = vrs ? PyObject_CallFunctionObjArgs(c->m[v->method], vrs, vals, NULL) : NULL;
    Py_XDECREF(vrs);
    Py_XDECREF(vals);
    Py_XDECREF(r);
    return r ? 0 : -1;
}

/* A list of n items made by `make` (NULL if one fails); needs the GIL. */
static PyObject *build(size_t n, PyObject *(*make)(const void *, size_t), const void *in) {
    PyObject *list = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list && i < n; ++i) {
        PyObject *item = make(in, i);
        if (!item) {
            Py_CLEAR(list);
            break;
        }
        PyList_SET_ITEM(list, (Py_ssize_t)i, item);
    }
    return list;
}

static PyObject *make_real(const void *in, size_t i) { return PyFloat_FromDouble(((const fmi2Real *)in)[i]); }
static PyObject *make_int(const void *in, size_t i) { return PyLong_FromLong(((const fmi2Integer *)in)[i]); }
static PyObject *make_bool(const void *in, size_t i) { return PyBool_FromLong(((const fmi2Boolean *)in)[i]); }
static PyObject *make_str(const void *in, size_t i) { return PyUnicode_FromString(((const fmi2String *)in)[i]); }

/* ---- getters ------------------------------------------------------------------------------------- */

static int get_real_work(Inst *c, void *ctx) {
    Values *v = (Values *)ctx;
    int rc;
    PyObject *r = fetch(c, v, &rc);
    for (size_t i = 0; r && rc == 0 && i < v->n; ++i) {
        double x = PyFloat_AsDouble(PyList_GET_ITEM(r, (Py_ssize_t)i));
        if (PyErr_Occurred()) {
            rc = -1;
        } else if (!isfinite(x)) {
            char name[256];
            var_name(c, v->vr[i], name, sizeof name);
            logf_(c, fmi2Error, "%s: %s = %g is not a finite number", c->name, name, x);
            rc = -2;
        } else {
            ((fmi2Real *)v->out)[i] = x;
        }
    }
    Py_XDECREF(r);
    return rc;
}

static int get_int_work(Inst *c, void *ctx) {
    Values *v = (Values *)ctx;
    int rc;
    PyObject *r = fetch(c, v, &rc);
    for (size_t i = 0; r && rc == 0 && i < v->n; ++i) {
        int overflow = 0;
        long long x = PyLong_AsLongLongAndOverflow(PyList_GET_ITEM(r, (Py_ssize_t)i), &overflow);
        if (PyErr_Occurred() || overflow || x < INT32_MIN || x > INT32_MAX) {
            PyErr_Clear();
            char name[256];
            var_name(c, v->vr[i], name, sizeof name);
            logf_(c, fmi2Error, "%s: %s holds a value outside the FMI Integer range [%d, %d]", c->name, name,
                  INT32_MIN, INT32_MAX);
            rc = -2;
        } else {
            ((fmi2Integer *)v->out)[i] = (fmi2Integer)x;
        }
    }
    Py_XDECREF(r);
    return rc;
}

static int get_bool_work(Inst *c, void *ctx) {
    Values *v = (Values *)ctx;
    int rc;
    PyObject *r = fetch(c, v, &rc);
    for (size_t i = 0; r && rc == 0 && i < v->n; ++i) {
        int t = PyObject_IsTrue(PyList_GET_ITEM(r, (Py_ssize_t)i));
        if (t < 0) rc = -1;
        else ((fmi2Boolean *)v->out)[i] = t ? fmi2True : fmi2False;
    }
    Py_XDECREF(r);
    return rc;
}

static int get_string_work(Inst *c, void *ctx) {
    Values *v = (Values *)ctx;
    int rc;
    PyObject *r = fetch(c, v, &rc);
    PyObject *encoded = r ? PyList_New((Py_ssize_t)v->n) : NULL;
    if (r && !encoded) rc = -1;
    for (size_t i = 0; encoded && rc == 0 && i < v->n; ++i) {
        PyObject *item = PyList_GET_ITEM(r, (Py_ssize_t)i);
        PyObject *b = PyUnicode_Check(item) ? PyUnicode_AsUTF8String(item) : NULL;
        if (!b) {
            PyErr_Clear();
            char name[256];
            var_name(c, v->vr[i], name, sizeof name);
            logf_(c, fmi2Error, "%s: %s holds no text that can be encoded as UTF-8", c->name, name);
            rc = -2;
            break;
        }
        PyList_SET_ITEM(encoded, (Py_ssize_t)i, b);
        ((fmi2String *)v->out)[i] = PyBytes_AS_STRING(b);
    }
    if (rc == 0) /* valid until the next fmi2GetString at this depth (a logger's nested call keeps its own) */
        Py_XSETREF(c->strings[c->depth], encoded);
    else
        Py_XDECREF(encoded);
    Py_XDECREF(r);
    return rc;
}

/* A value reference that is not a variable of the call's type: refused, nothing changes. */
#define CHECK_REFERENCES(fn, type, kind)                                                              \
    long bad_ = bad_reference(c, vr, n, kind);                                                        \
    if (bad_ >= 0)                                                                                    \
        REJECT("%s: " #fn ": valueReference %u (argument %ld) is not a variable of type " #type " of this FMU", \
               c->name, vr[bad_], bad_)

#define GETTER(fn, type, kind, method_id, work)                                                       \
    EXPORT fmi2Status wc_##fn(fmi2Component comp, const fmi2ValueReference vr[], size_t n, type value[]) { \
        BEGIN(fn);                                                                                    \
        if (n > 0 && (!vr || !value))                                                                 \
            REJECT("%s: " #fn " with %zu values and a NULL %s array", c->name, n, !vr ? "valueReference" : "value"); \
        if (n > WC_MAX_VALUES) REJECT(WC_TOO_MANY, c->name, #fn, n, WC_MAX_VALUES);                    \
        if (n == 0) goto end;                                                                         \
        CHECK_REFERENCES(fn, type, kind);                                                             \
        Values v = {vr, n, NULL, value, method_id};                                                   \
        call.enter_error = 1; /* a value that cannot be given is a failed computation */              \
        CHECK(py_run(c, METHOD_NAMES[method_id], work, &v));                                          \
        END;                                                                                          \
    }

GETTER(fmi2GetReal, fmi2Real, 'R', M_get_real, get_real_work)
GETTER(fmi2GetInteger, fmi2Integer, 'I', M_get_integer, get_int_work)
GETTER(fmi2GetBoolean, fmi2Boolean, 'B', M_get_boolean, get_bool_work)
GETTER(fmi2GetString, fmi2String, 'S', M_get_string, get_string_work)

/* ---- setters ---------------------------------------------------------------------------------------- */

static int set_real_work(Inst *c, void *ctx) {
    Values *v = (Values *)ctx;
    return store(c, v, build(v->n, make_real, v->in));
}

static int set_int_work(Inst *c, void *ctx) {
    Values *v = (Values *)ctx;
    return store(c, v, build(v->n, make_int, v->in));
}

static int set_bool_work(Inst *c, void *ctx) {
    Values *v = (Values *)ctx;
    const fmi2Boolean *b = (const fmi2Boolean *)v->in;
    for (size_t i = 0; i < v->n; ++i)
        if (b[i] != fmi2True && b[i] != fmi2False) {
            char name[256];
            var_name(c, v->vr[i], name, sizeof name);
            logf_(c, fmi2Error, "%s: fmi2SetBoolean: %s = %d is invalid: must be fmi2True (1) or fmi2False (0)",
                  c->name, name, b[i]);
            return -2;
        }
    return store(c, v, build(v->n, make_bool, v->in));
}

static int set_string_work(Inst *c, void *ctx) {
    Values *v = (Values *)ctx;
    const fmi2String *s = (const fmi2String *)v->in;
    for (size_t i = 0; i < v->n; ++i) {
        long bad = s[i] ? wc_utf8_error((const unsigned char *)s[i]) : -2;
        if (bad == -1) continue;
        char name[256];
        var_name(c, v->vr[i], name, sizeof name);
        if (bad == -2)
            logf_(c, fmi2Error, "%s: fmi2SetString: the value for %s is a NULL pointer", c->name, name);
        else
            logf_(c, fmi2Error, "%s: fmi2SetString: the value for %s is not UTF-8 (byte 0x%02x at offset %ld)",
                  c->name, name, ((const unsigned char *)s[i])[bad], bad);
        return -2;
    }
    return store(c, v, build(v->n, make_str, v->in));
}

/* A rejected value changes nothing: the instance stays in its state. */
#define SETTER(fn, type, kind, method_id, work)                                                       \
    EXPORT fmi2Status wc_##fn(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const type value[]) { \
        BEGIN(fn);                                                                                    \
        if (n > 0 && (!vr || !value))                                                                 \
            REJECT("%s: " #fn " with %zu values and a NULL %s array", c->name, n, !vr ? "valueReference" : "value"); \
        if (n > WC_MAX_VALUES) REJECT(WC_TOO_MANY, c->name, #fn, n, WC_MAX_VALUES);                    \
        if (n == 0) goto end;                                                                         \
        CHECK_REFERENCES(fn, type, kind);                                                             \
        Values v = {vr, n, value, NULL, method_id};                                                   \
        CHECK(py_run(c, METHOD_NAMES[method_id], work, &v));                                          \
        END;                                                                                          \
    }

SETTER(fmi2SetReal, fmi2Real, 'R', M_set_real, set_real_work)
SETTER(fmi2SetInteger, fmi2Integer, 'I', M_set_integer, set_int_work)
SETTER(fmi2SetBoolean, fmi2Boolean, 'B', M_set_boolean, set_bool_work)
SETTER(fmi2SetString, fmi2String, 'S', M_set_string, set_string_work)

/* ---- doStep ---------------------------------------------------------------------------------------- */

typedef struct {
    double t, h;
    int proceed;
} Step;

static int step_work(Inst *c, void *ctx) {
    Step *s = (Step *)ctx;
    PyObject *tt = PyFloat_FromDouble(s->t), *hh = PyFloat_FromDouble(s->h);
    PyObject *r = (tt && hh) ? PyObject_CallFunctionObjArgs(c->m[M_do_step], tt, hh, NULL) : NULL;
    Py_XDECREF(tt);
    Py_XDECREF(hh);
    if (!r) return -1;
    s->proceed = PyObject_IsTrue(r);
    Py_DECREF(r);
    return s->proceed < 0 ? -1 : 0;
}

EXPORT fmi2Status wc_fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    BEGIN(fmi2DoStep);
    const char *problem = NULL;
    char detail[128] = "";
    if (noSetPrior != fmi2True && noSetPrior != fmi2False) {
        problem = "noSetFMUStatePriorToCurrentPoint is not fmi2True (1) or fmi2False (0)";
    } else if (!isfinite(t)) {
        problem = "currentCommunicationPoint must be a finite number";
    } else if (!(isfinite(h) && h > 0.0)) {
        problem = "communicationStepSize must be in (0, inf)";
    } else if (!isfinite(t + h)) {
        problem = "the step ends at a time that is not a finite number";
    } else if (h > c->max_step) {
        snprintf(detail, sizeof detail, " (%.17g s); nothing was computed", c->max_step);
        problem = "the step is longer than the longest step this FMU takes in one call";
    } else if (c->stop_defined && t + h > c->stop * (1.0 + 1e-12) + 1e-9 * h) {
        snprintf(detail, sizeof detail, " (stopTime = %.17g s)", c->stop);
        problem = "the step ends after the stop time given to fmi2SetupExperiment";
    }
    if (problem)
        REJECT("%s: fmi2DoStep(currentCommunicationPoint = %.17g s, communicationStepSize = %.17g s): %s%s", c->name,
               t, h, problem, detail);
    fmi2Status mismatch = fmi2OK;
    if (c->time_defined) {
        /* The master is free to choose its communication points (the FMI project's reading:
           modelica/Reference-FMUs#461); a point that is not where the FMU stands is a warning. */
        double tol = 1e-9 * h + 64.0 * 2.220446049250313e-16 * fmax(fabs(t), fabs(c->time));
        if (fabs(t - c->time) > tol) {
            mismatch = fmi2Warning;
            if (!c->time_warned)
                logf_(c, fmi2Warning,
                      "%s: fmi2DoStep(currentCommunicationPoint = %.17g s) while the FMU is at t = %.17g s: the step "
                      "of %.17g s starts from the FMU's state at %.17g s (reported once per instance)",
                      c->name, t, c->time, h, c->time);
            c->time_warned = 1;
        }
    }
    Step s = {t, h, 1};
    call.enter_error = 1;
    CHECK(py_run(c, "do_step", step_work, &s));
    if (!s.proceed) {
        call.status = fmi2Discard;
        call.next_state = ST_STEP_FAILED;
        c->terminated = 1;
    } else {
        c->time = t + h;
        c->time_defined = 1;
        call.status = mismatch;
    }
    END;
}
