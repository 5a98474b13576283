/*
 * wavecat native FMI 2.0 layer: the wire between an FMU's loader in the host and its worker process
 * (out-of-process execution, wavecat_remote.c and wavecat_worker.c).
 *
 * A frame is a uint32 length and that many bytes, over a Unix stream socket. A request is an
 * operation code and its arguments; a reply is the log messages the call made (in order), the
 * call's status and its results. Numbers are in native byte order (both ends are the same
 * machine); strings are a uint32 length (0xFFFFFFFF for NULL) and the bytes.
 */
#ifndef WAVECAT_WIRE_H
#define WAVECAT_WIRE_H

#include <stddef.h>
#include <stdint.h>

#define WC_WIRE_VERSION 2u /* 2: the hello says whether the worker maps the channel (wavecat_channel.h) */
#define WC_NULL_LENGTH 0xFFFFFFFFu
#define WC_MAX_LOGS 1000u          /* messages one reply carries at most (the worker drops the rest, and says so) */
#define WC_MAX_HELLO 65536u        /* bytes of the worker's first frame at most */

/* The operations: one per FMI 2.0 Co-Simulation function the worker serves. */
typedef enum {
    OP_HELLO = 1, /* the worker's first reply: its version and pid */
    OP_INSTANTIATE,
    OP_FREE,
    OP_DEBUG,
    OP_SETUP,
    OP_ENTER,
    OP_EXIT,
    OP_TERMINATE,
    OP_RESET,
    OP_GET_REAL,
    OP_GET_INTEGER,
    OP_GET_BOOLEAN,
    OP_GET_STRING,
    OP_SET_REAL,
    OP_SET_INTEGER,
    OP_SET_BOOLEAN,
    OP_SET_STRING,
    OP_GET_STATE,
    OP_SET_STATE,
    OP_FREE_STATE,
    OP_STATE_SIZE,
    OP_SERIALIZE,
    OP_DESERIALIZE,
    OP_DO_STEP,
    OP_CANCEL,
    OP_STATUS,      /* fmi2Get*Status: a type letter and the kind */
    OP_UNSUPPORTED, /* the derivative functions: which one */
} WcOp;

typedef struct {
    unsigned char *data;
    size_t len, cap;
    int failed; /* out of memory */
} WcBuf;

typedef struct {
    const unsigned char *p;
    size_t left;
    int failed; /* read past the end */
} WcRd;

void wc_buf_reset(WcBuf *b);
void wc_buf_free(WcBuf *b);
void wc_put(WcBuf *b, const void *v, size_t n);
void wc_put_u32(WcBuf *b, uint32_t v);
void wc_put_i32(WcBuf *b, int32_t v);
void wc_put_u64(WcBuf *b, uint64_t v);
void wc_put_f64(WcBuf *b, double v);
void wc_put_str(WcBuf *b, const char *s);               /* NULL allowed */
void wc_put_blob(WcBuf *b, const void *p, size_t n);    /* a uint32 length and n bytes (NULL: WC_NULL_LENGTH) */

uint32_t wc_get_u32(WcRd *r);
int32_t wc_get_i32(WcRd *r);
uint64_t wc_get_u64(WcRd *r);
double wc_get_f64(WcRd *r);
const void *wc_get(WcRd *r, size_t n);                  /* a pointer to n bytes of the frame */
const char *wc_get_str(WcRd *r);                        /* NULL or a NUL-terminated string in the frame */
const void *wc_get_blob(WcRd *r, size_t *n);            /* NULL (and *n = 0) for a NULL blob */

/* Send a frame (MSG_NOSIGNAL: a dead peer is an error, not SIGPIPE): 0, or -1. */
int wc_send(int fd, const WcBuf *b);
/* Receive a frame into b within timeout_ms (< 0: no limit): 0, -1 (the peer is gone or the
   frame is malformed), -2 (timeout). */
int wc_recv(int fd, WcBuf *b, int timeout_ms);
/* wc_recv of a frame of at most `max` bytes: -3 (at once, nothing more read) for a longer one (wc_recv: one
   longer than any frame may be, 1 GiB). */
int wc_recv_max(int fd, WcBuf *b, int timeout_ms, size_t max);

#endif
