/*
 * wavecat FMI 2.0 bridge: FMU states.
 *
 * FMU states are owned by their instance: pointers are checked against the instance's list (an
 * unknown pointer is fmi2Error, never dereferenced), fmi2GetFMUstate into an existing state
 * overwrites it, fmi2FreeFMUstate sets the host's pointer to NULL, fmi2FreeInstance frees all. A
 * state holds the FMI state and time with the slave's state. Serialized bytes carry a header with
 * the format version, the FMU's GUID and a CRC-32 of all the bytes (wavecat_util.h), checked on
 * deserialization: the bytes of another FMU, of another format, truncated or changed are fmi2Error. The bytes that
 * fmi2SerializedFMUstateSize makes are kept for the fmi2SerializeFMUstate that follows it.
 */
#include "bridge.h"

#include <stdlib.h>
#include <string.h>

#include "common/wavecat_util.h"

static WcState *find_state(Inst *c, fmi2FMUstate p) {
    for (WcState *s = c->states; s; s = s->next)
        if ((void *)s == p) return s;
    return NULL;
}

static void drop_state(WcState *s) { /* needs the GIL */
    Py_XDECREF(s->py);
    Py_XDECREF(s->bytes);
    s->magic = 0;
    free(s);
}

void free_states(Inst *c) {
    WcState *s = c->states;
    while (s) {
        WcState *next = s->next;
        drop_state(s);
        s = next;
    }
    c->states = NULL;
}

#define NOT_OURS(fn, p)                                                                               \
    REJECT("%s: " fn ": %p is not an FMU state of this instance (taken by fmi2GetFMUstate or "          \
           "fmi2DeSerializeFMUstate on it and not freed)", c->name, (void *)(p))

typedef struct {
    WcState *s;     /* the state to fill (NULL: a new one) or to use */
    PyObject *data; /* deserialization: the slave's bytes */
    WcStateHeader h;
} StateWork;

static WcState *new_state(Inst *c) {
    WcState *s = (WcState *)calloc(1, sizeof(WcState));
    if (!s) return NULL;
    s->magic = STATE_MAGIC;
    s->next = c->states;
    c->states = s;
    return s;
}

static int get_state_work(Inst *c, void *ctx) {
    StateWork *w = (StateWork *)ctx;
    PyObject *py = PyObject_CallNoArgs(c->m[M__get_fmu_state]);
    if (!py) return -1;
    drain_queue(c);
    if (c->log.worst >= fmi2Error || (!w->s && !(w->s = new_state(c)))) {
        if (c->log.worst < fmi2Error) logf_(c, fmi2Error, "%s: fmi2GetFMUstate: out of memory", c->name);
        Py_DECREF(py);
        return -2;
    }
    WcState *s = w->s;
    Py_XSETREF(s->py, py);
    Py_CLEAR(s->bytes);
    s->fmi_state = c->state == ST_ERROR ? c->prev_state : c->state;
    s->time_defined = c->time_defined;
    s->time = c->time;
    s->stop_defined = c->stop_defined;
    s->stop = c->stop;
    s->terminated = c->terminated;
    return 0;
}

EXPORT fmi2Status wc_fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    BEGIN(fmi2GetFMUstate);
    if (!state) REJECT("%s: fmi2GetFMUstate with a NULL FMUstate pointer", c->name);
    StateWork w = {NULL, NULL, {0}};
    if (*state && !(w.s = find_state(c, *state))) NOT_OURS("fmi2GetFMUstate (into an existing state)", *state);
    CHECK(py_run(c, "_get_fmu_state", get_state_work, &w));
    *state = w.s;
    END;
}

static int set_state_work(Inst *c, void *ctx) {
    PyObject *r = PyObject_CallOneArg(c->m[M__set_fmu_state], ((StateWork *)ctx)->s->py);
    Py_XDECREF(r);
    return r ? 0 : -1;
}

EXPORT fmi2Status wc_fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    BEGIN(fmi2SetFMUstate);
    StateWork w = {find_state(c, state), NULL, {0}};
    if (!w.s) NOT_OURS("fmi2SetFMUstate", state);
    call.enter_error = 1;
    CHECK(py_run(c, "_set_fmu_state", set_state_work, &w));
    call.next_state = w.s->fmi_state;
    c->time_defined = w.s->time_defined;
    c->time = w.s->time;
    c->stop_defined = w.s->stop_defined;
    c->stop = w.s->stop;
    c->terminated = w.s->terminated;
    END;
}

static int drop_work(Inst *c, void *ctx) {
    (void)c;
    drop_state((WcState *)ctx);
    return 0;
}

EXPORT fmi2Status wc_fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) {
    BEGIN(fmi2FreeFMUstate);
    if (!state || !*state) goto end; /* nothing to free */
    WcState **link = &c->states;
    while (*link && (void *)*link != *state) link = &(*link)->next;
    if (!*link) NOT_OURS("fmi2FreeFMUstate", *state);
    WcState *s = *link;
    *link = s->next;
    *state = NULL;
    CHECK(py_run(c, "freeing an FMU state", drop_work, s));
    END;
}

/* The slave's bytes of state `s` (kept in s->bytes); needs the GIL. */
static int bytes_work(Inst *c, void *ctx) {
    WcState *s = ((StateWork *)ctx)->s;
    if (s->bytes) return 0;
    PyObject *b = PyObject_CallMethod(c->cls, STATE_TO_BYTES, "O", s->py);
    if (!b) return -1;
    if (!PyBytes_Check(b)) {
        Py_DECREF(b);
        logf_(c, fmi2Error, "%s: %s returned no bytes", c->name, STATE_TO_BYTES);
        return -2;
    }
    s->bytes = b;
    return 0;
}

EXPORT fmi2Status wc_fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    BEGIN(fmi2SerializedFMUstateSize);
    StateWork w = {find_state(c, state), NULL, {0}};
    if (!w.s) NOT_OURS("fmi2SerializedFMUstateSize", state);
    if (!size) REJECT("%s: fmi2SerializedFMUstateSize: size is a NULL pointer", c->name);
    CHECK(py_run(c, STATE_TO_BYTES, bytes_work, &w));
    *size = wc_header_size(c->guid) + (size_t)PyBytes_GET_SIZE(w.s->bytes);
    END;
}

typedef struct {
    StateWork w;
    unsigned char *out;
    size_t size;
} Serialize;

static int serialize_work(Inst *c, void *ctx) {
    Serialize *z = (Serialize *)ctx;
    WcState *s = z->w.s;
    int rc = bytes_work(c, &z->w);
    if (rc != 0) return rc;
    size_t n = (size_t)PyBytes_GET_SIZE(s->bytes), head = wc_header_size(c->guid);
    if (z->size != head + n) {
        logf_(c, fmi2Error, "%s: fmi2SerializeFMUstate: size %zu is not the %zu bytes that "
              "fmi2SerializedFMUstateSize gives", c->name, z->size, head + n);
        return -2;
    }
    WcStateHeader h = {s->fmi_state, s->time_defined, s->stop_defined, s->terminated, s->time, s->stop};
    wc_header_write(z->out, c->guid, &h, PyBytes_AS_STRING(s->bytes), (uint64_t)n);
    Py_CLEAR(s->bytes); /* serialized: the state may change before the next size query */
    return 0;
}

EXPORT fmi2Status wc_fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    BEGIN(fmi2SerializeFMUstate);
    Serialize z = {{find_state(c, state), NULL, {0}}, (unsigned char *)bytes, size};
    if (!z.w.s) NOT_OURS("fmi2SerializeFMUstate", state);
    if (!bytes) REJECT("%s: fmi2SerializeFMUstate: the byte array is a NULL pointer", c->name);
    CHECK(py_run(c, STATE_TO_BYTES, serialize_work, &z));
    END;
}

static int deserialize_work(Inst *c, void *ctx) {
    StateWork *w = (StateWork *)ctx;
    PyObject *py = PyObject_CallMethod(c->cls, STATE_FROM_BYTES, "O", w->data);
    if (!py) return -1;
    drain_queue(c);
    if (c->log.worst >= fmi2Error || !(w->s = new_state(c))) {
        if (c->log.worst < fmi2Error) logf_(c, fmi2Error, "%s: fmi2DeSerializeFMUstate: out of memory", c->name);
        Py_DECREF(py);
        return -2;
    }
    w->s->py = py;
    w->s->fmi_state = w->h.fmi_state;
    w->s->time_defined = w->h.time_defined;
    w->s->stop_defined = w->h.stop_defined;
    w->s->terminated = w->h.terminated;
    w->s->time = w->h.time;
    w->s->stop = w->h.stop;
    return 0;
}

static int bytes_of(Inst *c, void *ctx) {
    Serialize *z = (Serialize *)ctx;
    z->w.data = PyBytes_FromStringAndSize((const char *)z->out, (Py_ssize_t)z->size);
    int rc = z->w.data ? deserialize_work(c, &z->w) : -1;
    Py_CLEAR(z->w.data);
    return rc;
}

EXPORT fmi2Status wc_fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                             fmi2FMUstate *state) {
    BEGIN(fmi2DeSerializeFMUstate);
    if (!state || (!bytes && size > 0))
        REJECT("%s: fmi2DeSerializeFMUstate: a NULL pointer for the bytes or the state", c->name);
    Serialize z = {{NULL, NULL, {0}}, NULL, 0};
    size_t offset = 0;
    char why[512];
    if (wc_header_read((const unsigned char *)bytes, size, c->guid, &z.w.h, &offset, why, sizeof why))
        REJECT("%s: fmi2DeSerializeFMUstate: %s", c->name, why);
    int st = z.w.h.fmi_state;
    if (!(st == ST_INSTANTIATED || st == ST_INIT || st == ST_STEP_COMPLETE || st == ST_STEP_FAILED ||
          st == ST_TERMINATED))
        REJECT("%s: fmi2DeSerializeFMUstate: the state's FMI state %d is none this FMU saves", c->name, st);
    z.out = (unsigned char *)bytes + offset;
    z.size = size - offset;
    CHECK(py_run(c, STATE_FROM_BYTES, bytes_of, &z));
    *state = z.w.s;
    END;
}
