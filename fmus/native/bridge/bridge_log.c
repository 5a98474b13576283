/*
 * wavecat FMI 2.0 bridge: messages.
 *
 * A call never calls the host while it works: what it logs (its own lines, the slave's queued
 * messages, a Python exception) is collected in the instance's list, and the call's END takes the
 * whole list off the instance and hands it to the host's logger, without the GIL, after the call's
 * outcome is settled. A logger that calls the instance again (FMI does not forbid it) therefore
 * finds an instance in a consistent state, with an empty list of its own, and nothing of the outer
 * call is touched by it. Messages are passed as a format string with every '%' doubled, so hosts
 * that format and hosts that print see the same text.
 */
#include "bridge.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/wavecat_util.h"

static const char *status_category(fmi2Status status) {
    switch (status) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

void log_text(Inst *c, fmi2Status status, const char *category, const char *text) {
    Messages *m = &c->log;
    if (status > m->worst) m->worst = status;
    if (m->n == m->cap) {
        size_t cap = m->cap ? 2 * m->cap : 8;
        Message *grown = (Message *)realloc(m->items, cap * sizeof *grown);
        if (!grown) return; /* out of memory: the message is lost, its status still counts */
        m->items = grown;
        m->cap = cap;
    }
    Message msg = {status, strdup(category ? category : status_category(status)), strdup(text ? text : "")};
    if (!msg.category || !msg.text) {
        free(msg.category);
        free(msg.text);
        return;
    }
    m->items[m->n++] = msg;
}

void logf_(Inst *c, fmi2Status status, const char *fmt, ...) {
    char text[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    log_text(c, status, NULL, text);
}

void clear_messages(Messages *m) {
    for (size_t i = 0; i < m->n; ++i) {
        free(m->items[i].category);
        free(m->items[i].text);
    }
    free(m->items);
    m->items = NULL;
    m->n = m->cap = 0;
    m->worst = fmi2OK;
}

/* One queued pythonfmu log record (status, category, msg) into c->log; needs the GIL. */
static void take_record(Inst *c, PyObject *msg) {
    PyObject *st = PyObject_GetAttrString(msg, "status");
    PyObject *cat = PyObject_GetAttrString(msg, "category");
    PyObject *txt = PyObject_GetAttrString(msg, "msg");
    long status = st ? PyLong_AsLong(st) : (long)fmi2Error;
    if (status < fmi2OK || status > fmi2Fatal) status = fmi2Error;
    PyErr_Clear();
    const char *category = (cat && PyUnicode_Check(cat)) ? PyUnicode_AsUTF8(cat) : NULL;
    if (!category) PyErr_Clear();
    PyObject *s = txt ? PyObject_Str(txt) : NULL;
    const char *text = s ? PyUnicode_AsUTF8(s) : NULL;
    if (!text) {
        PyErr_Clear();
        text = "(a message that cannot be shown)";
    }
    log_text(c, (fmi2Status)status, category, text);
    Py_XDECREF(s);
    Py_XDECREF(st);
    Py_XDECREF(cat);
    Py_XDECREF(txt);
}

void drain_queue(Inst *c) {
    if (!c->queue || !PyList_Check(c->queue) || PyList_GET_SIZE(c->queue) == 0) return;
    PyObject *batch = PyList_GetSlice(c->queue, 0, PyList_GET_SIZE(c->queue)); /* off the queue first */
    if (!batch || PyList_SetSlice(c->queue, 0, PyList_GET_SIZE(batch), NULL) != 0) {
        PyErr_Clear();
        Py_XDECREF(batch);
        log_text(c, fmi2Error, NULL, "the slave's messages cannot be read (out of memory)");
        return;
    }
    for (Py_ssize_t i = 0; i < PyList_GET_SIZE(batch); ++i) take_record(c, PyList_GET_ITEM(batch, i));
    Py_DECREF(batch);
}

void log_exception(Inst *c, const char *where) {
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    const char *tname = type ? ((PyTypeObject *)type)->tp_name : "error";
    PyObject *s = value ? PyObject_Str(value) : NULL;
    const char *text = s ? PyUnicode_AsUTF8(s) : NULL;
    if (!text) {
        PyErr_Clear();
        text = "";
    }
    drain_queue(c);
    logf_(c, fmi2Error, "%s: %s failed: %s: %.1500s", c->name, where, tname, text);
    Py_XDECREF(s);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
}

static int category_selected(const Inst *c, const char *category) {
    if (c->n_categories == 0) return 1;
    for (size_t i = 0; i < c->n_categories; ++i)
        if (strcmp(category, c->categories[i]) == 0) return 1;
    return 0;
}

void flush_log(Inst *c, Messages *batch) {
    for (size_t i = 0; i < batch->n && !c->doomed; ++i) {
        const Message *msg = &batch->items[i];
        /* read at each message: a logger may have switched logging (fmi2SetDebugLogging) */
        if (!c->cb.logger || !(msg->status >= fmi2Warning || (c->logging_on && category_selected(c, msg->category))))
            continue;
        char *fmt = wc_escape_percent(msg->text);
        if (!fmt) continue;
        c->cb.logger(c->cb.componentEnvironment, c->name, msg->status, msg->category, fmt);
        free(fmt);
    }
    clear_messages(batch);
}
